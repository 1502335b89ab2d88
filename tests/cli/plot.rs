//! `stopgo plot` end to end: every kind of picture from inputs whose content is known in
//! closed form (constant speeds, a travelling wave, hand-made gain grids and sweeps, the
//! paper's mean driver, the oracle's Fig. 3 population), checked in the SVG itself —
//! well-formed XML, the number of line pieces and cells the geometry implies, the colours of
//! the known speed levels, the labels — plus PNG headers and the refusals of bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

use stopgo_testdata::reference;

fn stopgo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .output()
        .expect("run stopgo")
}

fn plot(args: &[&str]) -> String {
    let out = stopgo(args);
    assert!(
        out.status.success(),
        "stopgo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg_path = args[args.iter().position(|a| *a == "--out").expect("--out") + 1];
    let svg = std::fs::read_to_string(svg_path).expect("read svg");
    if let Err(e) = well_formed(&svg) {
        panic!("{svg_path}: not well-formed XML: {e}");
    }
    svg
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A minimal XML well-formedness check: tags nest and close, attribute values are quoted,
/// `&` starts an entity, one root element.
fn well_formed(text: &str) -> Result<(), String> {
    let b = text.as_bytes();
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'<' => {
                if text[i..].starts_with("<?") {
                    i += text[i..].find("?>").ok_or("unclosed <?")? + 2;
                    continue;
                }
                if text[i..].starts_with("<!--") {
                    i += text[i..].find("-->").ok_or("unclosed comment")? + 3;
                    continue;
                }
                // Find the end of the tag, skipping quoted attribute values.
                let mut j = i + 1;
                let mut quote = None;
                while j < b.len() {
                    match (b[j], quote) {
                        (b'"' | b'\'', None) => quote = Some(b[j]),
                        (q, Some(open)) if q == open => quote = None,
                        (b'>', None) => break,
                        (b'<', None) => return Err(format!("`<` inside a tag at byte {j}")),
                        _ => {}
                    }
                    j += 1;
                }
                if j >= b.len() {
                    return Err(format!("unclosed tag at byte {i}"));
                }
                let tag = &text[i + 1..j];
                if let Some(name) = tag.strip_prefix('/') {
                    let open = stack.pop().ok_or(format!("`</{name}>` closes nothing"))?;
                    if open != name.trim() {
                        return Err(format!("`<{open}>` closed by `</{name}>`"));
                    }
                } else {
                    let name: String = tag
                        .chars()
                        .take_while(|c| !c.is_whitespace() && *c != '/')
                        .collect();
                    if name.is_empty() {
                        return Err(format!("empty tag name at byte {i}"));
                    }
                    check_attributes(tag)?;
                    if stack.is_empty() {
                        roots += 1;
                    }
                    if !tag.ends_with('/') {
                        stack.push(name);
                    }
                }
                i = j + 1;
            }
            b'&' => {
                let rest = &text[i..];
                let ok = ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;", "&#"]
                    .iter()
                    .any(|e| rest.starts_with(e));
                if !ok {
                    return Err(format!("bare `&` at byte {i}"));
                }
                i += 1;
            }
            _ => i += 1,
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!("`<{open}>` never closed"));
    }
    if roots != 1 {
        return Err(format!("{roots} root elements"));
    }
    Ok(())
}

fn check_attributes(tag: &str) -> Result<(), String> {
    // After the name: `key="value"` pairs only.
    let body = tag.trim_end_matches('/');
    let mut rest = body
        .split_once(char::is_whitespace)
        .map_or("", |(_, r)| r)
        .trim();
    while !rest.is_empty() {
        let (key, after) = rest
            .split_once('=')
            .ok_or(format!("attribute without value in `<{tag}>`"))?;
        if key.trim().is_empty() || key.trim().contains(char::is_whitespace) {
            return Err(format!("bad attribute name `{key}` in `<{tag}>`"));
        }
        let after = after.trim_start();
        let q = after.chars().next().ok_or("missing attribute value")?;
        if q != '"' && q != '\'' {
            return Err(format!("unquoted attribute value in `<{tag}>`"));
        }
        let end = after[1..].find(q).ok_or("unterminated attribute value")?;
        rest = after[end + 2..].trim_start();
    }
    Ok(())
}

/// Elements of `tag` (e.g. "polyline") whose attribute `attr` is `value`.
fn elements<'a>(svg: &'a str, tag: &str, attr: &str, value: &str) -> Vec<&'a str> {
    let open = format!("<{tag} ");
    let want = format!("{attr}=\"{value}\"");
    svg.match_indices(&open)
        .map(|(i, _)| &svg[i..i + svg[i..].find('>').unwrap_or(0)])
        .filter(|e| e.contains(&want))
        .collect()
}

fn count(svg: &str, tag: &str) -> usize {
    svg.matches(&format!("<{tag} ")).count()
}

/// The points of a polyline element.
fn points(element: &str) -> Vec<(f64, f64)> {
    let start = element.find("points=\"").expect("points") + 8;
    let end = start + element[start..].find('"').expect("end of points");
    element[start..end]
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().expect("x"), y.parse().expect("y"))
        })
        .collect()
}

/// Texts of the SVG (the content of each `<text>`).
fn texts(svg: &str) -> Vec<String> {
    svg.match_indices("<text")
        .filter_map(|(i, _)| {
            let open_end = i + svg[i..].find('>')? + 1;
            let close = open_end + svg[open_end..].find("</text>")?;
            Some(svg[open_end..close].trim().to_string())
        })
        .collect()
}

fn has_text(svg: &str, needle: &str) -> bool {
    texts(svg).iter().any(|t| t.contains(needle))
}

// Colours of the default 12 speed levels, by hand from ColorBrewer RdYlBu's anchors at
// 0, 1/8, …, 1 (linear in between): level k is the map at (k + ½)/12.
/// Level 0, f = 1/24: a third of the way from (165,0,38) to (215,48,39).
const SLOWEST: &str = "#B61026";
/// Level 11, f = 23/24: two thirds from (69,117,180) to (49,54,149).
const FASTEST: &str = "#384B9F";
/// Level 6, f = 13/24: a third from (254,224,144) to (171,217,233) — the level of a
/// constant speed (its flat range is widened by ±0.5 m/s, so it sits in the middle).
const MIDDLE: &str = "#E2DEAE";

/// Vehicles at one constant speed, `x_i(t) = x0_i + v t`, optionally with ring spacings.
fn constant_speed_csv(x0: &[f64], v: f64, dt: f64, steps: usize, ring_m: Option<f64>) -> String {
    let mut out = String::from("t,vehicle,kind,x,v,a,spacing,gap\n");
    let n = x0.len();
    for k in 0..=steps {
        let t = k as f64 * dt;
        for i in 0..n {
            let x = x0[i] + v * t;
            let spacing = match (i, ring_m) {
                (0, Some(l)) => format!("{}", x0[n - 1] + l - x0[0]),
                (0, None) => String::new(),
                _ => format!("{}", x0[i - 1] - x0[i]),
            };
            let kind = if i == 0 && ring_m.is_none() {
                "leader"
            } else {
                "hdv"
            };
            out.push_str(&format!("{t},{i},{kind},{x},{v},0,{spacing},\n"));
        }
    }
    out
}

/// A stop-and-go ring: the speed field `v(x, t) = 8 − 7·((1 + cos(2π(x − c t)/L))/2)⁴`
/// travels upstream at c = −5 m/s; each vehicle integrates it (Euler, 0.1 s). Vehicle 3 is
/// a CAV. Speeds span 1..8 m/s, so both end levels of the colour scale appear.
fn ring_wave_csv(n: usize, l: f64, duration_s: f64) -> String {
    let dt = 0.1;
    let speed = |x: f64, t: f64| {
        let phase = 2.0 * std::f64::consts::PI * (x + 5.0 * t) / l;
        8.0 - 7.0 * (0.5 + 0.5 * phase.cos()).powi(4)
    };
    let mut x: Vec<f64> = (0..n).map(|i| -(i as f64) * l / n as f64).collect();
    let mut out = String::from("t,vehicle,kind,x,v,a,spacing,gap\n");
    let steps = (duration_s / dt).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let v: Vec<f64> = x.iter().map(|&xi| speed(xi, t)).collect();
        for i in 0..n {
            let spacing = if i == 0 {
                x[n - 1] + l - x[0]
            } else {
                x[i - 1] - x[i]
            };
            let kind = if i == 3 { "cav" } else { "hdv" };
            out.push_str(&format!(
                "{t},{i},{kind},{},{},0,{spacing},{}\n",
                x[i],
                v[i],
                spacing - 5.0
            ));
        }
        for i in 0..n {
            x[i] += v[i] * dt;
        }
    }
    out
}

#[test]
fn trajectory_of_a_stop_and_go_ring() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = write(dir.path(), "wave.csv", &ring_wave_csv(22, 230.0, 120.0));
    let out = dir.path().join("wave.svg");
    let svg = plot(&["plot", "trajectory", s(&csv), "--out", s(&out)]);
    // The ring length is inferred from vehicle 0's spacing: 230 m.
    assert!(has_text(&svg, "x mod 230 m"), "{:?}", texts(&svg));
    // Both ends of the speed range are drawn in their level's colour.
    assert!(!elements(&svg, "polyline", "stroke", SLOWEST).is_empty());
    assert!(!elements(&svg, "polyline", "stroke", FASTEST).is_empty());
    // The CAV is outlined (black, 2 + 3 px) and named in the legend.
    assert!(!elements(&svg, "polyline", "stroke-width", "5").is_empty());
    assert!(has_text(&svg, "CAV"));
    assert!(has_text(&svg, "speed v (m/s)") && has_text(&svg, "time t (s)"));
    // Every point stays inside the plotting area: wrapped, nothing drawn across the seam.
    let ys: Vec<f64> = elements(&svg, "polyline", "stroke", SLOWEST)
        .iter()
        .flat_map(|e| points(e))
        .map(|p| p.1)
        .collect();
    let (lo, hi) = ys
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    assert!(lo >= 30.0 && hi <= 600.0, "y pixels {lo}..{hi}");
    assert!(std::fs::metadata(&out).expect("svg").len() < 600_000);
}

/// Four vehicles 25 m apart on a 100 m ring at 10 m/s for 25 s: each drives 250 m, so its
/// line is cut at every seam it crosses, `⌊(x0 + 250)/L⌋ − ⌊x0/L⌋ + 1` pieces.
#[test]
fn ring_lines_are_cut_at_the_seam() {
    let dir = tempfile::tempdir().expect("tempdir");
    let x0 = [12.5, -12.5, -37.5, -62.5];
    let csv = write(
        dir.path(),
        "ring.csv",
        &constant_speed_csv(&x0, 10.0, 0.5, 50, Some(100.0)),
    );
    let pieces = |l: f64| -> usize {
        x0.iter()
            .map(|&x| ((x + 250.0) / l).floor() as i64 - (x / l).floor() as i64 + 1)
            .sum::<i64>() as usize
    };
    let out = dir.path().join("a.svg");
    let svg = plot(&["plot", "trajectory", s(&csv), "--out", s(&out)]);
    assert_eq!(
        elements(&svg, "polyline", "stroke", MIDDLE).len(),
        pieces(100.0)
    );
    assert_eq!(pieces(100.0), 14);
    let out = dir.path().join("b.svg");
    let svg = plot(&[
        "plot",
        "trajectory",
        s(&csv),
        "--out",
        s(&out),
        "--ring-length",
        "50",
    ]);
    assert_eq!(
        elements(&svg, "polyline", "stroke", MIDDLE).len(),
        pieces(50.0)
    );
    assert!(has_text(&svg, "x mod 50 m"));
    // Unwrapped: one straight line per vehicle, all with the same slope (one speed).
    let out = dir.path().join("c.svg");
    let svg = plot(&["plot", "trajectory", s(&csv), "--out", s(&out), "--no-wrap"]);
    let lines = elements(&svg, "polyline", "stroke", MIDDLE);
    assert_eq!(lines.len(), 4);
    let mut slopes = Vec::new();
    for line in lines {
        let p = points(line);
        let (a, b) = (p[0], p[p.len() - 1]);
        let slope = (b.1 - a.1) / (b.0 - a.0);
        for q in &p {
            // Pixels are whole numbers: within a pixel of the straight line.
            assert!(
                (a.1 + slope * (q.0 - a.0) - q.1).abs() <= 1.0,
                "{q:?} off the line"
            );
        }
        slopes.push(slope);
    }
    assert!(
        slopes.iter().all(|m| (m - slopes[0]).abs() < 0.01),
        "{slopes:?}"
    );
}

#[test]
fn heatmap_has_one_cell_run_per_vehicle_at_constant_speed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let x0 = [0.0, -30.0, -60.0, -90.0, -120.0];
    let csv = write(
        dir.path(),
        "open.csv",
        &constant_speed_csv(&x0, 10.0, 0.1, 600, None),
    );
    let out = dir.path().join("h.svg");
    let svg = plot(&["plot", "heatmap", s(&csv), "--out", s(&out)]);
    // Five rows of one colour, plus that level's band in the colour bar.
    assert_eq!(elements(&svg, "rect", "fill", MIDDLE).len(), 5 + 1);
    assert!(has_text(&svg, "vehicle"));
    // The wave file: both end levels appear as cells, and the file stays small.
    let csv = write(dir.path(), "wave.csv", &ring_wave_csv(22, 230.0, 120.0));
    let out = dir.path().join("w.svg");
    let svg = plot(&["plot", "heatmap", s(&csv), "--out", s(&out)]);
    assert!(elements(&svg, "rect", "fill", SLOWEST).len() > 1);
    assert!(elements(&svg, "rect", "fill", FASTEST).len() > 1);
}

#[test]
fn png_has_the_signature_and_the_size_asked_for() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = write(dir.path(), "wave.csv", &ring_wave_csv(10, 120.0, 30.0));
    for kind in ["trajectory", "heatmap"] {
        let out = dir.path().join(format!("{kind}.PNG"));
        let o = stopgo(&[
            "plot",
            kind,
            s(&csv),
            "--out",
            s(&out),
            "--width",
            "640",
            "--height",
            "400",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(&out).expect("png");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&bytes[12..16], b"IHDR");
        let be =
            |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        assert_eq!((be(16), be(20)), (640, 400));
    }
}

/// A 2 × 3 × 4 grid with n* = i1 + 2 i2 + 3 i3, best at the far corner (1, 2, 3), and one
/// infeasible triple (0, 2, 3) that lies on two of the three slices through the best point.
#[test]
fn optimize_panels_through_the_best_point() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut cube = vec![vec![vec![0i32; 4]; 3]; 2];
    for (i, a) in cube.iter_mut().enumerate() {
        for (j, b) in a.iter_mut().enumerate() {
            for (k, c) in b.iter_mut().enumerate() {
                *c = (i + 2 * j + 3 * k) as i32;
            }
        }
    }
    cube[0][2][3] = -2;
    let doc = serde_json::json!({
        "k1": [0.0, 0.1], "k2": [0.5, 1.0, 1.5], "k3": [0.1, 0.2, 0.3, 0.4],
        "n_stable": cube, "n_safe": cube, "n_star": cube,
        "best": {"k1": 0.1, "k2": 1.5, "k3": 0.4, "n_star": 14}
    });
    let json = write(dir.path(), "opt.json", &doc.to_string());
    let out = dir.path().join("opt.svg");
    let svg = plot(&["plot", "optimize", s(&json), "--out", s(&out)]);
    for caption in [
        "k1 × k2 at k3 = 0.4",
        "k1 × k3 at k2 = 1.5",
        "k2 × k3 at k1 = 0.1",
    ] {
        assert!(has_text(&svg, caption), "{caption}: {:?}", texts(&svg));
    }
    // The best point: a white ring and a black ring in each panel.
    assert_eq!(count(&svg, "circle"), 6);
    // Infeasible (grey): one cell in each of two panels, one box in the legend.
    assert_eq!(elements(&svg, "rect", "fill", "#C8C8C8").len(), 3);
    assert!(has_text(&svg, "infeasible"));
    assert!(has_text(&svg, "k1 (1/s²)") && has_text(&svg, "k3 (1/s)"));
}

#[test]
fn sweep_lines_by_group() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Rows 2 (no y) is left out; group 2 has one point, group 10 has x = 1 twice (mean 3).
    let text = "run,/vehicles/1/model/tau_s,/g,collided,tet_s,tit_s2,min_ttc_s,min_gap_m,max_amplification,string_stable\n\
                0,1,10,false,2,0,,5,1.1,true\n\
                1,1,10,false,4,0,,5,1.2,true\n\
                2,2,10,false,,0,,5,1.3,false\n\
                3,1,2,true,7,0,,5,1.4,false\n\
                4,3,10,false,6,0,,5,1.5,false\n";
    let csv = write(dir.path(), "sweep.csv", text);
    let out = dir.path().join("s.svg");
    let svg = plot(&[
        "plot",
        "sweep",
        s(&csv),
        "--x",
        "tau_s",
        "--y",
        "tet_s",
        "--group",
        "/g",
        "--out",
        s(&out),
    ]);
    assert!(has_text(&svg, "g = 2") && has_text(&svg, "g = 10"));
    assert!(has_text(&svg, "τ of vehicle group 1 (s)") && has_text(&svg, "TET (s)"));
    // One marker per row with both values.
    assert_eq!(count(&svg, "circle"), 4);
    // Group 10 has no value at x = 2: its line does not join x = 1 to x = 3 across it, and
    // the missing row is a cross (two line elements) on the bottom edge.
    let orange = elements(&svg, "polyline", "stroke", "#FF7F0E");
    assert!(orange.iter().all(|e| points(e).len() < 3), "{orange:?}");
    assert!(has_text(&svg, "no value"));
}

/// The mean line of x = 1..5 with no value at x = 3 is two polylines (1–2 and 4–5); with
/// the value there, one of five points.
#[test]
fn sweep_lines_break_at_missing_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    let draw = |y3: &str, name: &str| {
        let text = format!("run,/a_s,y\n0,1,1\n1,2,2\n2,3,{y3}\n3,4,1\n4,5,2\n");
        let csv = write(dir.path(), &format!("{name}.csv"), &text);
        let out = dir.path().join(format!("{name}.svg"));
        let svg = plot(&[
            "plot",
            "sweep",
            s(&csv),
            "--x",
            "a_s",
            "--y",
            "y",
            "--out",
            s(&out),
        ]);
        elements(&svg, "polyline", "stroke", "#1F77B4")
            .iter()
            .map(|e| points(e).len())
            .collect::<Vec<_>>()
    };
    assert_eq!(draw("", "gap"), vec![2, 2]);
    assert_eq!(draw("3", "whole"), vec![5]);
}

/// Pixels of an RGB colour `c` that lie strictly between white and `c`: anti-aliased edges
/// of a line of that colour. Returns how many distinct such shades the picture has.
fn shades_between_white_and(png: &[u8], c: (u8, u8, u8)) -> usize {
    let pixmap = resvg::tiny_skia::Pixmap::decode_png(png).expect("decode png");
    let mut shades = std::collections::BTreeSet::new();
    for p in pixmap.pixels() {
        let p = p.demultiply();
        let px = [p.red(), p.green(), p.blue()];
        let full = [c.0, c.1, c.2];
        // The fraction of the colour mixed into white, from the channel that moves most.
        let t = (255.0 - f64::from(px[0])) / (255.0 - f64::from(full[0]));
        if !(0.1..0.9).contains(&t) {
            continue;
        }
        let on_mix = (0..3).all(|k| {
            let want = 255.0 - t * (255.0 - f64::from(full[k]));
            (f64::from(px[k]) - want).abs() <= 6.0
        });
        if on_mix {
            shades.insert((t * 20.0).round() as i32);
        }
    }
    shades.len()
}

#[test]
fn png_lines_are_anti_aliased() {
    let dir = tempfile::tempdir().expect("tempdir");
    // One diagonal line, corner to corner, in the first series colour (31, 119, 180).
    let csv = write(dir.path(), "d.csv", "run,x,y\n0,0,0\n1,1,1\n");
    let out = dir.path().join("d.png");
    let o = stopgo(&[
        "plot",
        "sweep",
        s(&csv),
        "--x",
        "x",
        "--y",
        "y",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(&out).expect("png");
    // A hard-edged line has none of these shades; an anti-aliased one many.
    let shades = shades_between_white_and(&png, (31, 119, 180));
    assert!(
        shades > 2,
        "only {shades} shades between white and the line's colour"
    );
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// Font sizes of an SVG's texts.
fn font_sizes(svg: &str) -> Vec<f64> {
    svg.match_indices("font-size=\"")
        .map(|(i, m)| {
            let v = &svg[i + m.len()..];
            v[..v.find('"').expect("end")].parse().expect("number")
        })
        .collect()
}

#[test]
fn axis_labels_can_be_set() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = write(dir.path(), "l.csv", "run,x,y\n0,0,0\n1,1,1\n");
    let out = dir.path().join("l.svg");
    let svg = plot(&[
        "plot",
        "sweep",
        s(&csv),
        "--x",
        "x",
        "--y",
        "y",
        "--out",
        s(&out),
        "--xlabel",
        "delay τ (s)",
        "--ylabel",
        "gain G (dB)",
    ]);
    assert!(has_text(&svg, "delay τ (s)") && has_text(&svg, "gain G (dB)"));
    let wave = write(dir.path(), "wave.csv", &ring_wave_csv(10, 120.0, 30.0));
    let out = dir.path().join("t.svg");
    let svg = plot(&[
        "plot",
        "trajectory",
        s(&wave),
        "--out",
        s(&out),
        "--xlabel",
        "Zeit (s)",
        "--ylabel",
        "Ort (m)",
    ]);
    assert!(has_text(&svg, "Zeit (s)") && has_text(&svg, "Ort (m)"));
    assert!(!has_text(&svg, "time t (s)"));
}

#[test]
fn dpi_scales_pixels_and_text() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wave = write(dir.path(), "wave.csv", &ring_wave_csv(10, 120.0, 30.0));
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["plot", "trajectory", s(&wave), "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = stopgo(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(&out).expect("output")
    };
    let size = ["--width", "600", "--height", "400"];
    assert_eq!(png_size(&run("a.png", &size)), (600, 400));
    let dpi200 = [&size[..], &["--dpi", "200"]].concat();
    assert_eq!(png_size(&run("b.png", &dpi200)), (1200, 800));
    let max = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
    let base = max(font_sizes(&String::from_utf8(run("a.svg", &size)).unwrap()));
    let twice = max(font_sizes(
        &String::from_utf8(run("b.svg", &dpi200)).unwrap(),
    ));
    assert!(
        base > 5.0 && (twice / base - 2.0).abs() < 0.02,
        "{base} → {twice}"
    );
    // A picture three times the default size has text about three times as large.
    let big = ["--width", "3300", "--height", "1950"];
    let tripled = max(font_sizes(&String::from_utf8(run("c.svg", &big)).unwrap()));
    let default = max(font_sizes(&String::from_utf8(run("d.svg", &[])).unwrap()));
    assert!(
        (tripled / default - 3.0).abs() < 0.05,
        "{default} → {tripled}"
    );
    // Still only .svg and .png; and a resolution that makes a side too long is refused.
    for (name, args, needle) in [
        ("x.jpg", vec!["--dpi", "200"], ".png"),
        ("e.svg", vec!["--dpi", "0"], "--dpi"),
        ("e.png", vec!["--dpi", "1300"], "--dpi"),
        ("e.svg", vec!["--width", "5000", "--dpi", "300"], "8000"),
    ] {
        let out = dir.path().join(name);
        let mut all = vec!["plot", "trajectory", s(&wave), "--out", s(&out)];
        all.extend(args);
        let o = stopgo(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        assert!(err.contains(needle), "{all:?}: {err}");
    }
}

const MEAN_DRIVERS: &str = r#"{"format": 1, "name": "mean-drivers", "equilibrium_speed_mps": 20.1168,
  "vehicles": [
    {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
    {"type": "hdv", "count": 3, "model": {"type": "fvdm", "alpha_per_s": 0.04,
     "beta_per_s": 0.185, "tau_s": 1.0, "spacing_m": 30.125}}],
  "time": {"dt_s": 0.05, "duration_s": 10}}"#;

#[test]
fn gain_marks_the_critical_frequency_of_the_mean_driver() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "mean.json", MEAN_DRIVERS);
    let out = dir.path().join("g.svg");
    let svg = plot(&["plot", "gain", s(&scenario), "--out", s(&out)]);
    // docs/model.md §5: the mean driver (α 0.04, β 0.185, τ 1 s) has ω_c = 0.3615263 rad/s.
    assert!(has_text(&svg, "ω_c = 0.3615 rad/s"), "{:?}", texts(&svg));
    assert!(has_text(&svg, "max ω_c = 0.3615 rad/s (ω̄)"));
    assert!(has_text(&svg, "CAV 1: |T_A|") && has_text(&svg, "Π|T|: vehicle 1 to 4"));
    // Three ω_c marks on |T| = 1 and the legend's sample of them.
    assert_eq!(count(&svg, "circle"), 3 + 1);
    assert!(has_text(&svg, "frequency ω (rad/s)"));
}

#[test]
fn nstar_of_two_scenarios_in_one_figure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let r = reference("fig3_recommended.json");
    let n_star = r["scenarios"]["homo_delay"]["scalar"]["n_star"]
        .as_i64()
        .expect("n_star");
    // The oracle's homogeneous population with delay: 60 mean drivers behind (0, 1, 0.5).
    let homo = MEAN_DRIVERS
        .replace("\"mean-drivers\"", "\"homo-delay\"")
        .replace("\"count\": 3", "\"count\": 60")
        .replace(
            "\"k3\": 0.5}",
            "\"k3\": 0.5, \"lambda2_s\": 1.125, \"lambda3_m\": 2.0}",
        );
    let a = write(dir.path(), "homo.json", &homo);
    let b = write(dir.path(), "mean.json", MEAN_DRIVERS);
    let out = dir.path().join("n.svg");
    let svg = plot(&["plot", "nstar", s(&a), s(&b), "--out", s(&out)]);
    assert!(
        has_text(
            &svg,
            &format!("homo-delay: n_stable (n* = {n_star} of 60 HDVs)")
        ),
        "{:?}",
        texts(&svg)
    );
    assert!(
        has_text(&svg, "mean-drivers: n_stable") && has_text(&svg, "mean-drivers: n_safe (η = 2)")
    );
    // Without a CAV there is nothing to count: refused.
    let no_cav = write(
        dir.path(),
        "nocav.json",
        &MEAN_DRIVERS.replace(
            r#"{"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},"#,
            "",
        ),
    );
    let o = stopgo(&[
        "plot",
        "nstar",
        s(&no_cav),
        "--out",
        s(&dir.path().join("x.svg")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no CAV"));
}

#[test]
fn bad_input_is_refused_with_status_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o.svg");
    let o = s(&out);
    let refused = |args: &[&str], needle: &str| {
        let r = stopgo(args);
        let err = String::from_utf8_lossy(&r.stderr).into_owned();
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
        assert!(!out.exists(), "{args:?} left an output");
    };
    let missing = dir.path().join("missing.csv");
    refused(
        &["plot", "trajectory", s(&missing), "--out", o],
        "no such file",
    );
    refused(&["plot", "histogram", s(&missing), "--out", o], "histogram");
    let no_v = write(dir.path(), "nov.csv", "t,vehicle,x\n0,0,1\n");
    refused(
        &["plot", "heatmap", s(&no_v), "--out", o],
        "missing column `v`",
    );
    let bad_row = write(
        dir.path(),
        "bad.csv",
        "t,vehicle,x,v\n0,0,1,2\n0,1,0,fast\n",
    );
    refused(&["plot", "trajectory", s(&bad_row), "--out", o], "line 3");
    let csv = write(
        dir.path(),
        "c.csv",
        &constant_speed_csv(&[0.0, -30.0], 10.0, 0.1, 20, None),
    );
    refused(
        &[
            "plot",
            "trajectory",
            s(&csv),
            "--out",
            o,
            "--ring-length=-5",
        ],
        "--ring-length",
    );
    refused(
        &[
            "plot",
            "trajectory",
            s(&csv),
            "--out",
            o,
            "--from",
            "10",
            "--to",
            "20",
        ],
        "no time step",
    );
    let sweep = write(dir.path(), "s.csv", "run,/seed,tet_s\n0,1,0.5\n");
    refused(
        &[
            "plot",
            "sweep",
            s(&sweep),
            "--x",
            "omega",
            "--y",
            "tet_s",
            "--out",
            o,
        ],
        "the columns are: run, /seed, tet_s",
    );
    let opt = write(dir.path(), "opt.json", r#"{"k1": [0], "k2": [1]}"#);
    refused(&["plot", "optimize", s(&opt), "--out", o], "opt.json");
    let scenario = write(
        dir.path(),
        "bad.json",
        r#"{"format": 1, "name": "x", "vehicles": [], "time": {"dt_s": 0.1, "duration_s": 1}, "typo": 1}"#,
    );
    refused(&["plot", "gain", s(&scenario), "--out", o], "bad.json");
    refused(
        &[
            "plot",
            "trajectory",
            s(&csv),
            "--out",
            s(&dir.path().join("no/such/dir.svg")),
        ],
        "does not exist",
    );
    // An existing picture is kept unless --force.
    std::fs::write(&out, "keep").expect("write");
    let r = stopgo(&["plot", "trajectory", s(&csv), "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&out).expect("kept"), "keep");
    let r = stopgo(&["plot", "trajectory", s(&csv), "--out", o, "--force"]);
    assert!(r.status.success());
    assert!(std::fs::read_to_string(&out)
        .expect("replaced")
        .starts_with("<svg"));
}

/// 300 vehicles × 2001 steps (600k rows): at most 100 lines drawn (1 in 3), each sampled
/// every `k = ⌈2001 / 290⌉` steps — 290 samples fit in 1100 px less 230 px of margins and
/// colour bar at 3 px a sample (SVG) — plus the last step, which the stride misses.
#[test]
fn big_files_are_thinned_to_the_picture() {
    let dir = tempfile::tempdir().expect("tempdir");
    let x0: Vec<f64> = (0..300).map(|i| -30.0 * i as f64).collect();
    let csv = write(
        dir.path(),
        "big.csv",
        &constant_speed_csv(&x0, 10.0, 0.05, 2000, None),
    );
    let out = dir.path().join("big.svg");
    let started = Instant::now();
    let svg = plot(&["plot", "trajectory", s(&csv), "--out", s(&out)]);
    let elapsed = started.elapsed();
    eprintln!("300 vehicles × 2001 steps: {elapsed:?}");
    let lines = elements(&svg, "polyline", "stroke", MIDDLE);
    assert_eq!(lines.len(), 100);
    let (steps, target) = (2001usize, 290usize);
    let k = steps.div_ceil(target);
    let expected = steps.div_ceil(k) + usize::from((steps - 1) % k != 0);
    assert_eq!((k, expected), (7, 287));
    for line in lines {
        assert_eq!(points(line).len(), expected);
    }
    assert!(has_text(&svg, "1 in 3 of 300 vehicles"));
    let started = Instant::now();
    let out = dir.path().join("big-heat.svg");
    let svg = plot(&["plot", "heatmap", s(&csv), "--out", s(&out)]);
    eprintln!("heatmap of the same: {:?}", started.elapsed());
    // 650 px less 120 of margins, 2 px a row: 265 rows of one or two vehicles.
    assert_eq!(elements(&svg, "rect", "fill", MIDDLE).len(), 265 + 1);
}
