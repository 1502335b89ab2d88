//! The `/scene` and `/tf` messages: the platoon as cubes on a road, for Foxglove's 3D panel.
//!
//! Open road: the road runs along +x in the frame `world`, each vehicle a cube whose front is
//! at its `x`. Ring: the road is a circle of circumference L centred on the origin, a vehicle
//! at arc length `x mod L` counter-clockwise from +x, its cube yawed along the tangent.
//! `/tf` places a frame `platoon` at the middle of the platoon (open road) or at the centre of
//! the ring, so the panel can follow the platoon as it drives off.
//!
//! The messages are Foxglove's (`foxglove::messages`). Everything that does not change from
//! frame to frame is encoded once: the ring road, and each vehicle's cube with placeholders
//! where its position, orientation and colour go; a frame copies the cubes and writes the
//! doubles into their places, which keeps a 1000-vehicle scene as cheap as a memcpy.

use std::f64::consts::TAU;

use foxglove::messages::{
    Color, CubePrimitive, Duration, FrameTransform, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, Vector3,
};
use prost::Message as _;

use super::proto_buf::{len_field_len, timestamp, ProtoBuf};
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
/// `SceneUpdate.entities`, `SceneEntity.timestamp`, `SceneEntity.cubes`.
const ENTITIES_FIELD: u32 = 2;
const TIMESTAMP_FIELD: u32 = 1;
const CUBES_FIELD: u32 = 8;

/// What the cubes' colour shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorBy {
    /// Leader light grey, human drivers blue, CAVs orange.
    #[default]
    Kind,
    /// Red (slow) through yellow to green (fast) over the speed range.
    Speed,
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn kind_color(kind: VehicleKind) -> Color {
    match kind {
        VehicleKind::Leader => rgba(0.85, 0.85, 0.85, 1.0),
        VehicleKind::Hdv => rgba(0.2, 0.45, 0.95, 1.0),
        VehicleKind::Cav => rgba(1.0, 0.55, 0.1, 1.0),
    }
}

/// Colour of bin `k` of `SPEED_BINS`: red → yellow → green.
fn speed_color(k: usize) -> [f64; 4] {
    let f = k as f64 / (SPEED_BINS - 1) as f64;
    [(2.0 * (1.0 - f)).min(1.0), (2.0 * f).min(1.0), 0.1, 1.0]
}

fn point(x: f64, y: f64, z: f64) -> Point3 {
    Point3 { x, y, z }
}

/// The doubles of a cube that change from frame to frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    X,
    Y,
    Qz,
    Qw,
    R,
    G,
    B,
    A,
}
const SLOTS: [Slot; 8] = [
    Slot::X,
    Slot::Y,
    Slot::Qz,
    Slot::Qw,
    Slot::R,
    Slot::G,
    Slot::B,
    Slot::A,
];

/// A placeholder no real value has: a NaN with a payload that names the slot.
fn placeholder(slot: usize) -> f64 {
    f64::from_bits(0x7ff8_5700_90c0_0000 | slot as u64)
}

/// One vehicle's cube, encoded, with where each changing double is.
struct CubeTemplate {
    bytes: Vec<u8>,
    /// Offsets in `bytes` of the slots' little-endian doubles, in the order of `SLOTS` that
    /// this road and colouring change.
    offsets: Vec<usize>,
}

impl CubeTemplate {
    /// `cube` with the placeholder of every slot in `slots` already in place.
    fn new(cube: &CubePrimitive, slots: &[Slot]) -> Self {
        let bytes = cube.encode_to_vec();
        let offsets = slots
            .iter()
            .map(|&slot| {
                let k = SLOTS.iter().position(|&s| s == slot).unwrap_or(0);
                let needle = placeholder(k).to_le_bytes();
                // Built here from distinct placeholders: each occurs exactly once.
                bytes
                    .windows(8)
                    .position(|w| w == needle)
                    .unwrap_or_else(|| unreachable!("placeholder {slot:?} in its cube"))
            })
            .collect();
        Self { bytes, offsets }
    }
}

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
    /// Which doubles of a cube change, as indices into `SLOTS`: the position (and orientation
    /// on a ring), the colour when it shows the speed.
    slots: Vec<usize>,
    cubes: Vec<CubeTemplate>,
    /// The cubes' bytes in the entity: keys, lengths and cubes.
    cubes_len: usize,
    /// The entity `platoon` without its timestamp and cubes.
    platoon_head: Vec<u8>,
    /// Ring only: the road entity without its timestamp (constant).
    ring_road: Vec<u8>,
}

/// An entity of the scene with no timestamp and no primitives.
fn entity(id: &str) -> SceneEntity {
    SceneEntity {
        frame_id: WORLD_FRAME.into(),
        id: id.into(),
        // Zero: until replaced by the next frame's.
        lifetime: Some(Duration::default()),
        ..SceneEntity::default()
    }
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
        let mut slots = vec![Slot::X];
        if ring_length_m.is_some() {
            slots.extend([Slot::Y, Slot::Qz, Slot::Qw]);
        }
        if color_by == ColorBy::Speed {
            slots.extend([Slot::R, Slot::G, Slot::B, Slot::A]);
        }
        let p = |slot: Slot| placeholder(SLOTS.iter().position(|&s| s == slot).unwrap_or(0));
        let ring = ring_length_m.is_some();
        let cubes: Vec<CubeTemplate> = kinds
            .iter()
            .zip(lengths_m)
            .map(|(&kind, &length_m)| {
                let color = match color_by {
                    ColorBy::Kind => kind_color(kind),
                    ColorBy::Speed => rgba(p(Slot::R), p(Slot::G), p(Slot::B), p(Slot::A)),
                };
                let cube = CubePrimitive {
                    pose: Some(Pose {
                        position: Some(Vector3 {
                            x: p(Slot::X),
                            y: if ring { p(Slot::Y) } else { 0.0 },
                            z: 0.5 * VEHICLE_HEIGHT_M,
                        }),
                        orientation: Some(Quaternion {
                            x: 0.0,
                            y: 0.0,
                            z: if ring { p(Slot::Qz) } else { 0.0 },
                            w: if ring { p(Slot::Qw) } else { 1.0 },
                        }),
                    }),
                    size: Some(Vector3 {
                        x: length_m,
                        y: VEHICLE_WIDTH_M,
                        z: VEHICLE_HEIGHT_M,
                    }),
                    color: Some(color),
                };
                CubeTemplate::new(&cube, &slots)
            })
            .collect();
        let cubes_len = cubes.iter().map(|c| len_field_len(c.bytes.len())).sum();
        let ring_road = ring_length_m
            .map(|l| ring_road(l).encode_to_vec())
            .unwrap_or_default();
        Self {
            ring_length_m,
            half_lengths_m: lengths_m.iter().map(|l| 0.5 * l).collect(),
            color_by,
            speed_range_mps,
            slots: slots
                .iter()
                .map(|slot| SLOTS.iter().position(|s| s == slot).unwrap_or(0))
                .collect(),
            cubes,
            cubes_len,
            platoon_head: entity("platoon").encode_to_vec(),
            ring_road,
        }
    }

    fn color(&self, v_mps: f64) -> [f64; 4] {
        let (lo, hi) = self.speed_range_mps.unwrap_or((0.0, 30.0));
        let f = ((v_mps - lo) / (hi - lo)).clamp(0.0, 1.0);
        // NaN speed: clamp passes NaN through and `as` gives bin 0 (slow, red).
        let k = (f * (SPEED_BINS - 1) as f64).round() as usize;
        speed_color(k.min(SPEED_BINS - 1))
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

    /// The `/scene` message of one frame (`foxglove.SceneUpdate`): the road entity and the
    /// platoon entity.
    pub(crate) fn write_scene(&self, buf: &mut ProtoBuf, ns: u64, x_m: &[f64], v_mps: &[f64]) {
        let stamp = timestamp(ns).encode_to_vec();
        let stamp_len = len_field_len(stamp.len());
        // The road.
        let open;
        let road = match self.ring_length_m {
            Some(_) => &self.ring_road,
            None => {
                open = open_road(&self.half_lengths_m, x_m).encode_to_vec();
                &open
            }
        };
        buf.len_prefix(ENTITIES_FIELD, stamp_len + road.len());
        buf.len_field(TIMESTAMP_FIELD, &stamp);
        buf.raw(road);
        // The platoon: its head, then one cube per vehicle in the lane (a vehicle that has cut
        // out, or not yet cut in, has NaN values: no cube; the entity replaces the last one).
        let cubes_len = if x_m.iter().any(|x| x.is_nan()) {
            self.cubes
                .iter()
                .zip(x_m)
                .filter(|(_, x)| !x.is_nan())
                .map(|(c, _)| len_field_len(c.bytes.len()))
                .sum()
        } else {
            self.cubes_len
        };
        buf.len_prefix(
            ENTITIES_FIELD,
            stamp_len + self.platoon_head.len() + cubes_len,
        );
        buf.len_field(TIMESTAMP_FIELD, &stamp);
        buf.raw(&self.platoon_head);
        let mut values = [0.0; 8];
        for (i, (&x, &v)) in x_m.iter().zip(v_mps).enumerate() {
            if x.is_nan() {
                continue;
            }
            let cube = &self.cubes[i];
            let centre_m = x - self.half_lengths_m[i];
            match self.ring_length_m {
                None => values[0] = centre_m,
                Some(length_m) => {
                    let radius_m = length_m / TAU;
                    let theta = TAU * centre_m.rem_euclid(length_m) / length_m;
                    let (sin, cos) = theta.sin_cos();
                    // Heading along the tangent of counter-clockwise travel: yaw θ + π/2.
                    let (qz, qw) = (0.5 * theta + std::f64::consts::FRAC_PI_4).sin_cos();
                    values[..4].copy_from_slice(&[radius_m * cos, radius_m * sin, qz, qw]);
                }
            }
            if self.color_by == ColorBy::Speed {
                values[4..].copy_from_slice(&self.color(v));
            }
            buf.len_prefix(CUBES_FIELD, cube.bytes.len());
            let start = buf.bytes.len();
            buf.raw(&cube.bytes);
            let placed = &mut buf.bytes[start..];
            for (&k, &offset) in self.slots.iter().zip(&cube.offsets) {
                placed[offset..offset + 8].copy_from_slice(&values[k].to_le_bytes());
            }
        }
    }

    /// The `/tf` message (`foxglove.FrameTransform`): `platoon` in `world`, at the middle
    /// between the first and the last vehicle on an open road, at the origin on a ring.
    pub(crate) fn write_transform(&self, buf: &mut ProtoBuf, ns: u64, x_m: &[f64]) {
        // The last vehicle in the lane (ids that have cut out or not yet in are NaN).
        let last = x_m.iter().rev().find(|x| !x.is_nan());
        let middle_m = match (self.ring_length_m, x_m.first(), last) {
            (None, Some(first), Some(last)) => 0.5 * (first + last),
            _ => 0.0,
        };
        let tf = FrameTransform {
            timestamp: Some(timestamp(ns)),
            parent_frame_id: WORLD_FRAME.into(),
            child_frame_id: PLATOON_FRAME.into(),
            translation: Some(Vector3 {
                x: if middle_m.is_finite() { middle_m } else { 0.0 },
                y: 0.0,
                z: 0.0,
            }),
            rotation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        };
        tf.encode_raw(&mut buf.bytes);
    }
}

/// A line on the ground of the scene.
fn line(kind: i32, thickness_m: f64, color: Color, points: Vec<Point3>) -> LinePrimitive {
    LinePrimitive {
        r#type: kind,
        pose: Some(Pose {
            position: Some(Vector3::default()),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        thickness: thickness_m,
        scale_invariant: false,
        points,
        color: Some(color),
        ..LinePrimitive::default()
    }
}

/// `LinePrimitive` types: line strip, line loop, line list.
const LINE_STRIP: i32 = 0;
const LINE_LOOP: i32 = 1;
const LINE_LIST: i32 = 2;

/// The open road's entity without its timestamp: a grey band from behind the last vehicle to
/// ahead of the first, and white dashes fixed on the ground so the motion shows when the
/// camera follows the platoon.
fn open_road(half_lengths_m: &[f64], x_m: &[f64]) -> SceneEntity {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (&x, &half) in x_m.iter().zip(half_lengths_m) {
        lo = lo.min(x - 2.0 * half);
        hi = hi.max(x);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 0.0);
    }
    let (lo, hi) = (lo - ROAD_MARGIN_M, hi + ROAD_MARGIN_M);
    let band = line(
        LINE_STRIP,
        ROAD_WIDTH_M,
        rgba(0.3, 0.3, 0.3, 1.0),
        vec![point(lo, 0.0, 0.0), point(hi, 0.0, 0.0)],
    );
    let mut spacing_m = DASH_SPACING_M;
    while (hi - lo) / spacing_m > MAX_DASHES {
        spacing_m *= 10.0;
    }
    let mut dashes = Vec::new();
    let mut k = (lo / spacing_m).ceil();
    while k * spacing_m + DASH_LENGTH_M <= hi {
        let start_m = k * spacing_m;
        dashes.push(point(start_m, 0.0, 0.01));
        dashes.push(point(start_m + DASH_LENGTH_M, 0.0, 0.01));
        k += 1.0;
    }
    let mut road = entity("road");
    road.lines = vec![
        band,
        line(LINE_LIST, 0.15, rgba(1.0, 1.0, 1.0, 1.0), dashes),
    ];
    road
}

/// The ring's road entity without its timestamp: a closed grey band of circumference
/// `length_m`, and a white tick across it every 25 m.
fn ring_road(length_m: f64) -> SceneEntity {
    let radius_m = length_m / TAU;
    let circle = (0..RING_SEGMENTS)
        .map(|k| {
            let (sin, cos) = (TAU * k as f64 / RING_SEGMENTS as f64).sin_cos();
            point(radius_m * cos, radius_m * sin, 0.0)
        })
        .collect();
    let ticks = (length_m / DASH_SPACING_M).floor().max(1.0) as usize;
    let half_width_m = 0.4 * ROAD_WIDTH_M;
    let tick_points = (0..ticks)
        .flat_map(|k| {
            let (sin, cos) = (TAU * k as f64 / ticks as f64).sin_cos();
            [
                point(
                    (radius_m - half_width_m) * cos,
                    (radius_m - half_width_m) * sin,
                    0.01,
                ),
                point(
                    (radius_m + half_width_m) * cos,
                    (radius_m + half_width_m) * sin,
                    0.01,
                ),
            ]
        })
        .collect();
    let mut road = entity("road");
    road.lines = vec![
        line(LINE_LOOP, ROAD_WIDTH_M, rgba(0.3, 0.3, 0.3, 1.0), circle),
        line(LINE_LIST, 0.15, rgba(1.0, 1.0, 1.0, 1.0), tick_points),
    ];
    road
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn scene(writer: &mut SceneWriter, x: &[f64], v: &[f64]) -> Value {
        let mut buf = ProtoBuf::default();
        writer.fix_speed_range(v);
        writer.write_scene(&mut buf, 1_500_000_000, x, v);
        // Decoded by Foxglove's own type and by the schema in the file.
        let typed = foxglove::messages::SceneUpdate::decode(buf.bytes.as_slice()).unwrap();
        assert_eq!(typed.entities.len(), 2);
        crate::mcap::schema::test_decode(super::super::schema::SCENE_SCHEMA, &buf.bytes)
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
        assert!(p["x"].as_f64().unwrap().abs() < 1e-12);
        assert!((p["y"].as_f64().unwrap() - r).abs() < 1e-12);
        // Yaw π: q = (0, 0, sin π/2, cos π/2) = (0, 0, 1, 0).
        let q = &cube["pose"]["orientation"];
        assert!((q["z"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        assert!(q["w"].as_f64().unwrap().abs() < 1e-12);
        assert_eq!(cube["size"]["x"], 4.0);
        assert_eq!(cube["color"]["b"], 0.95);
        assert_eq!(s["entities"][1]["id"], "platoon");
        assert_eq!(s["entities"][1]["timestamp"], "1970-01-01T00:00:01.500Z");
        // The road: a loop of RING_SEGMENTS points, all at radius R.
        let road = &s["entities"][0]["lines"][0];
        assert_eq!(road["type"], LINE_LOOP);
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
        assert_eq!(cubes[0]["pose"]["orientation"]["w"], 1.0);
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
