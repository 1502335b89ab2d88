//! Colour: the continuous maps (speed, counts), the discrete levels a map is drawn in, and
//! the colours and dashes that keep many series apart.

use plotters::style::RGBColor;

/// A colour map: colours at positions 0..=1, linear in between.
#[derive(Debug, Clone, Copy)]
pub struct ColorMap {
    anchors: &'static [(f64, (u8, u8, u8))],
}

impl ColorMap {
    /// ColorBrewer RdYlBu: red slow, yellow middle, blue fast — the traffic convention of red
    /// for congestion, and readable with the common colour-vision deficiencies.
    pub const SPEED: ColorMap = ColorMap {
        anchors: &[
            (0.0, (165, 0, 38)),
            (0.125, (215, 48, 39)),
            (0.25, (244, 109, 67)),
            (0.375, (253, 174, 97)),
            (0.5, (254, 224, 144)),
            (0.625, (171, 217, 233)),
            (0.75, (116, 173, 209)),
            (0.875, (69, 117, 180)),
            (1.0, (49, 54, 149)),
        ],
    };

    /// Viridis (perceptually uniform, dark low, yellow high) for counts such as n*.
    pub const COUNT: ColorMap = ColorMap {
        anchors: &[
            (0.0, (68, 1, 84)),
            (0.125, (71, 44, 122)),
            (0.25, (59, 81, 139)),
            (0.375, (44, 113, 142)),
            (0.5, (33, 144, 141)),
            (0.625, (39, 173, 129)),
            (0.75, (92, 200, 99)),
            (0.875, (170, 220, 50)),
            (1.0, (253, 231, 37)),
        ],
    };

    /// Colour at `f` (clamped to 0..=1; NaN gives the low end).
    pub fn at(&self, f: f64) -> RGBColor {
        let f = if f.is_nan() { 0.0 } else { f.clamp(0.0, 1.0) };
        let a = self.anchors;
        let k = a
            .iter()
            .position(|&(p, _)| p >= f)
            .unwrap_or(a.len() - 1)
            .max(1);
        let ((p0, c0), (p1, c1)) = (a[k - 1], a[k]);
        let w = if p1 > p0 { (f - p0) / (p1 - p0) } else { 0.0 };
        let mix = |x: u8, y: u8| (f64::from(x) + w * (f64::from(y) - f64::from(x))).round() as u8;
        RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
    }
}

/// Equal-width colour levels over a value range. Discrete levels keep vector pictures small
/// (neighbouring cells or segments of one level merge) and read like contour bands.
#[derive(Debug, Clone, Copy)]
pub struct Levels {
    pub min: f64,
    pub max: f64,
    pub count: usize,
    pub map: ColorMap,
}

impl Levels {
    /// Levels over `[min, max]`; a degenerate range is widened by ±0.5 so every value has one.
    pub fn new(min: f64, max: f64, count: usize, map: ColorMap) -> Levels {
        let (min, max) = if max - min > 1e-9 * (1.0 + min.abs()) {
            (min, max)
        } else {
            (min - 0.5, max + 0.5)
        };
        Levels {
            min,
            max,
            count: count.max(1),
            map,
        }
    }

    /// Level of a value (clamped into range).
    pub fn index(&self, value: f64) -> usize {
        let f = (value - self.min) / (self.max - self.min);
        if f.is_nan() {
            return 0;
        }
        ((f * self.count as f64).floor().max(0.0) as usize).min(self.count - 1)
    }

    /// Colour of a level: the map at the middle of its band.
    pub fn colour(&self, level: usize) -> RGBColor {
        self.map.at((level as f64 + 0.5) / self.count as f64)
    }

    /// Value range of a level.
    pub fn bounds(&self, level: usize) -> (f64, f64) {
        let w = (self.max - self.min) / self.count as f64;
        (
            self.min + w * level as f64,
            self.min + w * (level + 1) as f64,
        )
    }
}

/// Series colours: Tableau 20, its ten strong colours first, then their light partners —
/// twenty that stay apart in print.
const TAB20: [(u8, u8, u8); 20] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (174, 199, 232),
    (255, 187, 120),
    (152, 223, 138),
    (255, 152, 150),
    (197, 176, 213),
    (196, 156, 148),
    (247, 182, 210),
    (199, 199, 199),
    (219, 219, 141),
    (158, 218, 229),
];

/// Colour of the i-th series (repeating after 20, then with [`series_dash`]).
pub fn series_colour(i: usize) -> RGBColor {
    let (r, g, b) = TAB20[i % TAB20.len()];
    RGBColor(r, g, b)
}

/// Dash and gap (px at scale 1) of the i-th series: solid for the first 20, then dashed,
/// then dotted, so that series 21 is not series 1 again.
pub fn series_dash(i: usize) -> Option<(f64, f64)> {
    match (i / TAB20.len()) % 3 {
        0 => None,
        1 => Some((8.0, 4.0)),
        _ => Some((2.0, 3.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_hits_its_anchors_and_interpolates() {
        let m = ColorMap::SPEED;
        assert_eq!(m.at(0.0), RGBColor(165, 0, 38));
        assert_eq!(m.at(1.0), RGBColor(49, 54, 149));
        assert_eq!(m.at(0.5), RGBColor(254, 224, 144));
        // Half way between (0.5, 254,224,144) and (0.625, 171,217,233).
        assert_eq!(m.at(0.5625), RGBColor(213, 221, 189));
        assert_eq!(m.at(-3.0), m.at(0.0));
        assert_eq!(m.at(7.0), m.at(1.0));
        assert_eq!(m.at(f64::NAN), m.at(0.0));
    }

    #[test]
    fn levels_split_the_range_evenly_and_clamp() {
        let l = Levels::new(0.0, 10.0, 5, ColorMap::SPEED);
        assert_eq!(l.index(0.0), 0);
        assert_eq!(l.index(1.999), 0);
        assert_eq!(l.index(2.0), 1);
        assert_eq!(l.index(10.0), 4);
        assert_eq!(l.index(-1.0), 0);
        assert_eq!(l.index(99.0), 4);
        assert_eq!(l.bounds(3), (6.0, 8.0));
        // A flat range still has levels.
        let flat = Levels::new(3.0, 3.0, 4, ColorMap::SPEED);
        assert_eq!((flat.min, flat.max), (2.5, 3.5));
        assert_eq!(flat.index(3.0), 2);
    }

    #[test]
    fn palette_has_twenty_distinct_colours_then_dashes() {
        let colours: std::collections::HashSet<(u8, u8, u8)> = (0..20)
            .map(series_colour)
            .map(|c| (c.0, c.1, c.2))
            .collect();
        assert_eq!(colours.len(), 20);
        assert!(series_dash(19).is_none() && series_dash(20).is_some());
        assert_ne!(series_dash(20), series_dash(40));
    }
}
