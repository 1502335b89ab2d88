//! The `/scene` and `/tf` messages: the platoon as cubes on a road, for Foxglove's 3D panel.
//!
//! Open road: the road runs along +x in the frame `world`, each vehicle a cube whose front is
//! at its `x`. Ring: the road is a circle of circumference L centred on the origin, a vehicle
//! at arc length `x mod L` counter-clockwise from +x, its cube yawed along the tangent.
//! `/tf` places a frame `platoon` at the middle of the platoon (open road) or at the centre of
//! the ring, so the panel can follow the platoon as it drives off.
//!
//! Everything that does not change from frame to frame (ids, sizes, colours by kind, the ring
//! road) is formatted once; a frame formats only the positions.

use std::f64::consts::TAU;
use std::fmt::Write as _;

use super::json_buf::JsonBuf;
use super::schema::{PLATOON_FRAME, WORLD_FRAME};
use stopgo_sim::observer::VehicleKind;

/// Cube width (across the road) and height, m.
pub const VEHICLE_WIDTH_M: f64 = 1.8;
pub const VEHICLE_HEIGHT_M: f64 = 1.5;
/// Drawn width of the road, m.
pub const ROAD_WIDTH_M: f64 = 3.5;
/// Road drawn beyond the first and last vehicle on an open road, m.
const ROAD_MARGIN_M: f64 = 50.0;
/// Distance markers: at most this many dashes on an open road (the spacing grows by ×10 beyond).
const MAX_DASHES: f64 = 400.0;
const DASH_SPACING_M: f64 = 25.0;
const DASH_LENGTH_M: f64 = 3.0;
/// Segments of the ring's circle.
const RING_SEGMENTS: usize = 256;
/// Colour bins of the speed colour map.
const SPEED_BINS: usize = 64;

/// What the cubes' colour shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorBy {
    /// Leader light grey, human drivers blue, CAVs orange.
    #[default]
    Kind,
    /// Red (slow) through yellow to green (fast) over the speed range.
    Speed,
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> String {
    format!("{{\"r\":{r},\"g\":{g},\"b\":{b},\"a\":{a}}}")
}

fn kind_color(kind: VehicleKind) -> String {
    match kind {
        VehicleKind::Leader => rgba(0.85, 0.85, 0.85, 1.0),
        VehicleKind::Hdv => rgba(0.2, 0.45, 0.95, 1.0),
        VehicleKind::Cav => rgba(1.0, 0.55, 0.1, 1.0),
    }
}

/// Colour of bin `k` of `SPEED_BINS`: red → yellow → green.
fn speed_color(k: usize) -> String {
    let f = k as f64 / (SPEED_BINS - 1) as f64;
    let r = (2.0 * (1.0 - f)).min(1.0);
    let g = (2.0 * f).min(1.0);
    // Rounded so the JSON stays short; the exact shade does not matter.
    let round = |c: f64| (c * 1000.0).round() / 1000.0;
    rgba(round(r), round(g), 0.1, 1.0)
}

/// Scene positions are written to the millimetre and orientations to 1e-6: the exact values
/// are in `/platoon/state`, and short fixed-point numbers keep the scene cheap to write and
/// to compress.
const POSITION_DECIMALS: u32 = 3;
const ORIENTATION_DECIMALS: u32 = 6;

/// Builds the scene messages of one run.
///
/// All the cubes are one entity, `platoon` (Foxglove draws the cubes of an entity together,
/// which stays fast for thousands of vehicles), beside the entity `road`.
pub(crate) struct SceneWriter {
    ring_length_m: Option<f64>,
    half_lengths_m: Vec<f64>,
    color_by: ColorBy,
    /// Speed range of the colour map; fixed at the first frame when not given.
    speed_range_mps: Option<(f64, f64)>,
    /// Per vehicle: from the cube's orientation (open road) or size (ring) to its colour.
    tails: Vec<String>,
    kind_colors: Vec<String>,
    palette: Vec<String>,
    /// Ring only: the road entity after its timestamp (constant).
    ring_road: String,
}

impl SceneWriter {
    /// `lengths_m` and `ring_length_m` must be finite and positive (checked by the caller).
    pub(crate) fn new(
        kinds: &[VehicleKind],
        lengths_m: &[f64],
        ring_length_m: Option<f64>,
        color_by: ColorBy,
        speed_range_mps: Option<(f64, f64)>,
    ) -> Self {
        let tails = lengths_m
            .iter()
            .map(|&length_m| {
                let mut tail = String::new();
                if ring_length_m.is_none() {
                    // Open road: y, z and the orientation never change.
                    let _ = write!(
                        tail,
                        ",\"y\":0,\"z\":{}}},\"orientation\":{{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}",
                        0.5 * VEHICLE_HEIGHT_M
                    );
                }
                let _ = write!(
                    tail,
                    "}},\"size\":{{\"x\":{},\"y\":{VEHICLE_WIDTH_M},\"z\":{VEHICLE_HEIGHT_M}}},\"color\":",
                    zmij::Buffer::new().format(length_m)
                );
                tail
            })
            .collect();
        let ring_road = ring_length_m.map(ring_road_json).unwrap_or_default();
        Self {
            ring_length_m,
            half_lengths_m: lengths_m.iter().map(|l| 0.5 * l).collect(),
            color_by,
            speed_range_mps,
            tails,
            kind_colors: kinds.iter().map(|&k| kind_color(k)).collect(),
            palette: (0..SPEED_BINS).map(speed_color).collect(),
            ring_road,
        }
    }

    fn color(&self, i: usize, v_mps: f64) -> &str {
        match (self.color_by, self.speed_range_mps) {
            (ColorBy::Speed, Some((lo, hi))) => {
                let f = ((v_mps - lo) / (hi - lo)).clamp(0.0, 1.0);
                // NaN speed: clamp passes NaN through and `as` gives bin 0 (slow, red).
                let k = (f * (SPEED_BINS - 1) as f64).round() as usize;
                &self.palette[k.min(SPEED_BINS - 1)]
            }
            _ => &self.kind_colors[i],
        }
    }

    /// Fixes the speed range of the colour map from the first drawn frame, when none was
    /// given, so that a colour means the same speed all through the replay. Call it before
    /// the first [`write_scene`](Self::write_scene).
    pub(crate) fn fix_speed_range(&mut self, v_mps: &[f64]) {
        if self.color_by == ColorBy::Speed && self.speed_range_mps.is_none() {
            let top = v_mps
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            self.speed_range_mps = Some((0.0, if top > 0.0 { 1.5 * top } else { 30.0 }));
        }
    }

    /// The `/scene` message of one frame: the road entity and the platoon entity.
    pub(crate) fn write_scene(&self, buf: &mut JsonBuf, ns: u64, x_m: &[f64], v_mps: &[f64]) {
        buf.raw("{\"deletions\":[],\"entities\":[{\"timestamp\":");
        buf.time(ns);
        match self.ring_length_m {
            Some(_) => buf.raw(&self.ring_road),
            None => self.write_open_road(buf, x_m),
        }
        buf.raw(",{\"timestamp\":");
        buf.time(ns);
        buf.raw(
            ",\"frame_id\":\"world\",\"id\":\"platoon\",\"lifetime\":{\"sec\":0,\"nsec\":0},\
             \"frame_locked\":false,\"metadata\":[],\"arrows\":[],\"cubes\":[",
        );
        for (i, (&x, &v)) in x_m.iter().zip(v_mps).enumerate() {
            if i > 0 {
                buf.raw(",");
            }
            buf.raw("{\"pose\":{\"position\":{\"x\":");
            let centre_m = x - self.half_lengths_m[i];
            match self.ring_length_m {
                None => buf.fixed(centre_m, POSITION_DECIMALS),
                Some(length_m) => {
                    let radius_m = length_m / TAU;
                    let theta = TAU * centre_m.rem_euclid(length_m) / length_m;
                    let (sin, cos) = theta.sin_cos();
                    // Heading along the tangent of counter-clockwise travel: yaw θ + π/2.
                    let (qz, qw) = (0.5 * theta + std::f64::consts::FRAC_PI_4).sin_cos();
                    buf.fixed(radius_m * cos, POSITION_DECIMALS);
                    buf.raw(",\"y\":");
                    buf.fixed(radius_m * sin, POSITION_DECIMALS);
                    buf.raw(",\"z\":");
                    buf.f64(0.5 * VEHICLE_HEIGHT_M);
                    buf.raw("},\"orientation\":{\"x\":0,\"y\":0,\"z\":");
                    buf.fixed(qz, ORIENTATION_DECIMALS);
                    buf.raw(",\"w\":");
                    buf.fixed(qw, ORIENTATION_DECIMALS);
                    buf.raw("}");
                }
            }
            buf.raw(&self.tails[i]);
            buf.raw(self.color(i, v));
            buf.raw("}");
        }
        buf.raw(
            "],\"spheres\":[],\"cylinders\":[],\"lines\":[],\"triangles\":[],\"texts\":[],\"models\":[]}]}",
        );
    }

    /// The road entity after its timestamp: a grey band from behind the last vehicle to ahead
    /// of the first, and white dashes fixed on the ground so the motion shows when the camera
    /// follows the platoon.
    fn write_open_road(&self, buf: &mut JsonBuf, x_m: &[f64]) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (&x, &half) in x_m.iter().zip(&self.half_lengths_m) {
            lo = lo.min(x - 2.0 * half);
            hi = hi.max(x);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 0.0);
        }
        let (lo, hi) = (lo - ROAD_MARGIN_M, hi + ROAD_MARGIN_M);
        buf.raw(
            ",\"frame_id\":\"world\",\"id\":\"road\",\"lifetime\":{\"sec\":0,\"nsec\":0},\
             \"frame_locked\":false,\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\
             \"cylinders\":[],\"lines\":[",
        );
        line_head(buf, 0, ROAD_WIDTH_M, &rgba(0.3, 0.3, 0.3, 1.0));
        buf.raw("{\"x\":");
        buf.f64(lo);
        buf.raw(",\"y\":0,\"z\":0},{\"x\":");
        buf.f64(hi);
        buf.raw(",\"y\":0,\"z\":0}");
        buf.raw(LINE_TAIL);
        let mut spacing_m = DASH_SPACING_M;
        while (hi - lo) / spacing_m > MAX_DASHES {
            spacing_m *= 10.0;
        }
        buf.raw(",");
        line_head(buf, 2, 0.15, &rgba(1.0, 1.0, 1.0, 1.0));
        let mut first = true;
        let mut k = (lo / spacing_m).ceil();
        while k * spacing_m + DASH_LENGTH_M <= hi {
            let start_m = k * spacing_m;
            if !first {
                buf.raw(",");
            }
            first = false;
            buf.raw("{\"x\":");
            buf.f64(start_m);
            buf.raw(",\"y\":0,\"z\":0.01},{\"x\":");
            buf.f64(start_m + DASH_LENGTH_M);
            buf.raw(",\"y\":0,\"z\":0.01}");
            k += 1.0;
        }
        buf.raw(LINE_TAIL);
        buf.raw("],\"triangles\":[],\"texts\":[],\"models\":[]}");
    }

    /// The `/tf` message: `platoon` in `world`, at the middle between the first and the last
    /// vehicle on an open road, at the origin on a ring.
    pub(crate) fn write_transform(&self, buf: &mut JsonBuf, ns: u64, x_m: &[f64]) {
        let middle_m = match (self.ring_length_m, x_m.first(), x_m.last()) {
            (None, Some(first), Some(last)) => 0.5 * (first + last),
            _ => 0.0,
        };
        buf.raw("{\"timestamp\":");
        buf.time(ns);
        buf.raw(",\"parent_frame_id\":\"");
        buf.raw(WORLD_FRAME);
        buf.raw("\",\"child_frame_id\":\"");
        buf.raw(PLATOON_FRAME);
        buf.raw("\",\"translation\":{\"x\":");
        buf.f64(if middle_m.is_finite() { middle_m } else { 0.0 });
        buf.raw(",\"y\":0,\"z\":0},\"rotation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}");
    }
}

const LINE_TAIL: &str = "],\"colors\":[],\"indices\":[]}";

/// A line primitive up to the opening of its `points` array.
fn line_head(buf: &mut JsonBuf, line_type: u64, thickness_m: f64, color: &str) {
    buf.raw("{\"type\":");
    buf.u64(line_type);
    buf.raw(
        ",\"pose\":{\"position\":{\"x\":0,\"y\":0,\"z\":0},\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}},\
         \"thickness\":",
    );
    buf.f64(thickness_m);
    buf.raw(",\"scale_invariant\":false,\"color\":");
    buf.raw(color);
    buf.raw(",\"points\":[");
}

/// The ring's road entity after its timestamp: a closed grey band of circumference
/// `length_m`, and a white tick across it every 25 m.
fn ring_road_json(length_m: f64) -> String {
    let radius_m = length_m / TAU;
    let mut buf = JsonBuf::default();
    buf.raw(
        ",\"frame_id\":\"world\",\"id\":\"road\",\"lifetime\":{\"sec\":0,\"nsec\":0},\
         \"frame_locked\":false,\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\
         \"cylinders\":[],\"lines\":[",
    );
    line_head(&mut buf, 1, ROAD_WIDTH_M, &rgba(0.3, 0.3, 0.3, 1.0));
    for k in 0..RING_SEGMENTS {
        let (sin, cos) = (TAU * k as f64 / RING_SEGMENTS as f64).sin_cos();
        if k > 0 {
            buf.raw(",");
        }
        point(&mut buf, radius_m * cos, radius_m * sin, 0.0);
    }
    buf.raw(LINE_TAIL);
    buf.raw(",");
    line_head(&mut buf, 2, 0.15, &rgba(1.0, 1.0, 1.0, 1.0));
    let ticks = (length_m / DASH_SPACING_M).floor().max(1.0) as usize;
    let half_width_m = 0.4 * ROAD_WIDTH_M;
    for k in 0..ticks {
        let (sin, cos) = (TAU * k as f64 / ticks as f64).sin_cos();
        if k > 0 {
            buf.raw(",");
        }
        point(
            &mut buf,
            (radius_m - half_width_m) * cos,
            (radius_m - half_width_m) * sin,
            0.01,
        );
        buf.raw(",");
        point(
            &mut buf,
            (radius_m + half_width_m) * cos,
            (radius_m + half_width_m) * sin,
            0.01,
        );
    }
    buf.raw(LINE_TAIL);
    buf.raw("],\"triangles\":[],\"texts\":[],\"models\":[]}");
    String::from_utf8(buf.bytes).unwrap_or_default()
}

fn point(buf: &mut JsonBuf, x: f64, y: f64, z: f64) {
    buf.raw("{\"x\":");
    buf.f64(x);
    buf.raw(",\"y\":");
    buf.f64(y);
    buf.raw(",\"z\":");
    buf.f64(z);
    buf.raw("}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn scene(writer: &mut SceneWriter, x: &[f64], v: &[f64]) -> Value {
        let mut buf = JsonBuf::default();
        writer.fix_speed_range(v);
        writer.write_scene(&mut buf, 1_500_000_000, x, v);
        serde_json::from_slice(&buf.bytes).unwrap()
    }

    /// On a ring of 100 m (radius 100/2π), a 4 m car whose front is at x = 127 m has its centre
    /// at arc 125 mod 100 = 25 m: a quarter turn, at (0, R), heading −x (yaw π).
    #[test]
    fn ring_places_cubes_on_the_circle_along_the_tangent() {
        let kinds = [VehicleKind::Hdv];
        let mut w = SceneWriter::new(&kinds, &[4.0], Some(100.0), ColorBy::Kind, None);
        let s = scene(&mut w, &[127.0], &[10.0]);
        let cube = &s["entities"][1]["cubes"][0];
        let r = 100.0 / TAU;
        let p = &cube["pose"]["position"];
        // To the millimetre.
        assert_eq!(p["x"].as_f64().unwrap(), 0.0);
        assert!((p["y"].as_f64().unwrap() - r).abs() <= 5e-4);
        // Yaw π: q = (0, 0, sin π/2, cos π/2) = (0, 0, 1, 0).
        let q = &cube["pose"]["orientation"];
        assert!((q["z"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        assert!(q["w"].as_f64().unwrap().abs() < 1e-12);
        assert_eq!(cube["size"]["x"], 4.0);
        assert_eq!(s["entities"][1]["id"], "platoon");
        // The road: a loop of RING_SEGMENTS points, all at radius R.
        let road = &s["entities"][0]["lines"][0];
        assert_eq!(road["type"], 1);
        let points = road["points"].as_array().unwrap();
        assert_eq!(points.len(), RING_SEGMENTS);
        for p in points {
            let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
            assert!((x.hypot(y) - r).abs() < 1e-9);
        }
    }

    #[test]
    fn open_road_cubes_sit_behind_their_front_and_colour_by_speed() {
        let kinds = [VehicleKind::Leader, VehicleKind::Cav];
        let mut w = SceneWriter::new(&kinds, &[5.0, 4.0], None, ColorBy::Speed, Some((0.0, 20.0)));
        let s = scene(&mut w, &[100.0, 70.0], &[20.0, 0.0]);
        let e = s["entities"].as_array().unwrap();
        assert_eq!(e.len(), 2);
        let cubes = e[1]["cubes"].as_array().unwrap();
        assert_eq!(cubes.len(), 2);
        assert_eq!(cubes[0]["pose"]["position"]["x"], 97.5);
        assert_eq!(cubes[1]["pose"]["position"]["x"], 68.0);
        assert_eq!(cubes[1]["size"]["x"], 4.0);
        // Fast is green, stopped is red.
        assert_eq!(cubes[0]["color"]["g"], 1.0);
        assert_eq!(cubes[0]["color"]["r"], 0.0);
        assert_eq!(cubes[1]["color"]["r"], 1.0);
        assert_eq!(cubes[1]["color"]["g"], 0.0);
        // Road from 50 m behind the last rear (66 m) to 50 m ahead of the first front.
        let road = &e[0]["lines"][0]["points"];
        assert_eq!(road[0]["x"], 16.0);
        assert_eq!(road[1]["x"], 150.0);
        // Dashes every 25 m: 25, 50, …, 125 (150 + 3 would pass the end).
        let dashes = e[0]["lines"][1]["points"].as_array().unwrap();
        assert_eq!(dashes.len(), 2 * 5);
        assert_eq!(dashes[0]["x"], 25.0);
    }
}
