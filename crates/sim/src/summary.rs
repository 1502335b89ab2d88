//! The run summary of docs/format.md §5: an observer that feeds the streaming safety and amplitude
//! accumulators of stopgo-metrics and, at the end, writes what a researcher looks at first.
//!
//! It sees every integration step whatever `record_every` ([`Cadence::EveryStep`]; docs/model.md
//! §6, docs/format.md §7): recording less thins the outputs, never the results. Every sum weighs
//! Δt = `dt_s`.

use rayon::prelude::*;
use serde::Serialize;
use stopgo_metrics::{
    ring_reference_mps, AmplitudeConfig, AmplitudeKind, DftWindow, MetricSet, MetricSetConfig,
    MetricsError, Road, SafetyConfig, Sample, PARALLEL_VEHICLES,
};

use crate::lane_event::LaneEvent;
use crate::leader::Leader;
use crate::observer::{
    Cadence, Frame, FrameFields, Observer, ObserverError, RunEnd, RunEvent, RunInfo, VehicleKind,
};
use crate::platoon::Override;
use crate::population::{Driver, Population, Vehicle};
use crate::simulation::RunSettings;

/// One follower's line of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleSummary {
    pub vehicle: usize,
    pub kind: VehicleKind,
    pub model: &'static str,
    pub alpha_per_s: Option<f64>,
    pub tau_s: Option<f64>,
    pub min_spacing_m: Option<f64>,
    pub max_spacing_m: Option<f64>,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    pub tet_s: f64,
    pub tit_s2: f64,
    pub drac_max_mps2: Option<f64>,
    pub spacing_violations_s: f64,
    pub speed_amplitude_mps: Option<f64>,
    pub amplification: Option<f64>,
    /// A CACC with a V2V link: how often it fell back to its ACC law, and for how long, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2v_fallbacks: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2v_fallback_s: Option<f64>,
}

/// A collision as the summary reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionSummary {
    pub t_s: f64,
    pub follower: usize,
    pub leader: usize,
}

/// The summary (docs/format.md §5), with a few fields more.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub seed: u64,
    pub steps: u64,
    pub dt_s: f64,
    pub wall_s: f64,
    pub vehicle_steps_per_s: f64,
    pub collided: bool,
    pub ttc_threshold_s: f64,
    pub tet_s: f64,
    pub tit_s2: f64,
    pub min_ttc_s: Option<f64>,
    pub min_gap_m: Option<f64>,
    /// How the run ended: `completed`, `collision`, `interrupted`, `non_finite` or
    /// `output_failed` ([`EndReason::as_str`](crate::observer::EndReason::as_str)).
    pub end: &'static str,
    pub t_end_s: f64,
    pub equilibrium_speed_mps: f64,
    pub collisions: Vec<CollisionSummary>,
    /// Largest follower amplification, and whether it grows along the platoon.
    pub max_amplification: Option<f64>,
    pub string_stable: Option<bool>,
    /// `dft` (amplitude at the leader's sine frequency) or `peak_to_peak`.
    pub amplitude_method: &'static str,
    /// Largest half peak-to-peak speed of any vehicle over the last quarter of the run, m/s:
    /// whether a wave is still there at the end (a ring's stop-and-go wave) or has died out.
    pub late_speed_amplitude_mps: Option<f64>,
    /// With V2V links: the fallbacks of every linked CACC, and their total time, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2v_fallbacks: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2v_fallback_s: Option<f64>,
    pub vehicles: Vec<VehicleSummary>,
}

impl Summary {
    /// The summary as `serde_json::to_string_pretty` writes it, byte for byte, with the
    /// vehicles' lines formatted in parallel: for a large platoon their tens of megabytes
    /// are otherwise a serial tail at the end of the run. `vehicles` is taken out for the
    /// head and put back.
    pub fn to_json_pretty(&mut self) -> Result<String, serde_json::Error> {
        // The vehicles' array sits at depth 1: its elements start at depth 2, four spaces.
        const INDENT: &[u8] = b"    ";
        let vehicles = std::mem::take(&mut self.vehicles);
        let head = serde_json::to_vec_pretty(&*self);
        let pieces: Result<Vec<Vec<u8>>, serde_json::Error> = vehicles
            .par_chunks(1 << 10)
            .map(|chunk| {
                let mut out = Vec::with_capacity(chunk.len() * 512);
                let mut one = Vec::with_capacity(512);
                for v in chunk {
                    one.clear();
                    serde_json::to_writer_pretty(&mut one, v)?;
                    // A string's newlines are escaped: every raw one is a line break.
                    out.extend_from_slice(b",\n");
                    out.extend_from_slice(INDENT);
                    for line in one.split_inclusive(|&b| b == b'\n') {
                        out.extend_from_slice(line);
                        if line.ends_with(b"\n") {
                            out.extend_from_slice(INDENT);
                        }
                    }
                }
                Ok(out)
            })
            .collect();
        self.vehicles = vehicles;
        let (head, pieces) = (head?, pieces?);
        // `… "vehicles": []\n}` becomes `… "vehicles": [\n    {…},\n    {…}\n  ]\n}`.
        let out = if self.vehicles.is_empty() {
            head
        } else {
            let start = head.strip_suffix(b"[]\n}").ok_or_else(|| {
                serde::ser::Error::custom("the summary's head does not end in its vehicles")
            })?;
            // One allocation of the whole (a caller's final newline included): growing a
            // buffer of tens of megabytes would copy it and fault in fresh pages at each doubling.
            let size = head.len() + pieces.iter().map(Vec::len).sum::<usize>() + 8;
            let mut out = Vec::with_capacity(size);
            out.extend_from_slice(start);
            out.push(b'[');
            for (k, piece) in pieces.iter().enumerate() {
                // Every element starts with ",\n": the first without its comma.
                out.extend_from_slice(if k == 0 { &piece[1..] } else { piece });
            }
            out.extend_from_slice(b"\n  ]\n}");
            out
        };
        // serde_json writes UTF-8, and only ASCII was added.
        String::from_utf8(out).map_err(serde::ser::Error::custom)
    }
}

/// What the summary says of a vehicle that does not change during the run.
#[derive(Debug, Clone, Copy)]
struct StaticRow {
    vehicle: usize,
    kind: VehicleKind,
    model: &'static str,
    alpha_per_s: Option<f64>,
    tau_s: Option<f64>,
    linked: bool,
}

/// What the summary needs to know of a run besides its frames.
#[derive(Debug, Clone, Copy)]
pub struct SummarySetup<'a> {
    pub population: &'a Population,
    pub leader: Option<&'a Leader>,
    /// The acceleration overrides, in the scenario's order (the first one sets a ring's
    /// reference amplitude).
    pub overrides: &'a [Override],
    pub settings: &'a RunSettings,
    /// TTC below this counts as exposure (TET, TIT), s.
    pub ttc_threshold_s: f64,
    /// Spacing bounds whose violations are reported, m.
    pub spacing_min_m: Option<f64>,
    pub spacing_max_m: Option<f64>,
    /// Cut-ins and cut-outs: each entering vehicle takes the next id, and the summary has a
    /// row for every id.
    pub events: &'a [LaneEvent],
}

/// Builds the [`Summary`] while the run goes.
pub struct SummaryObserver {
    metrics: MetricSet,
    collisions: Vec<CollisionSummary>,
    /// Per vehicle: fallbacks so far, their closed time, s, and the open one's start.
    fallbacks: Vec<(u64, f64, Option<f64>)>,
    static_rows: Vec<StaticRow>,
    scenario: String,
    seed: u64,
    dt_s: f64,
    v_star_mps: f64,
    n: usize,
    summary: Option<Summary>,
}

impl SummaryObserver {
    /// For a run set up as `setup` says.
    pub fn new(setup: &SummarySetup<'_>) -> Result<Self, MetricsError> {
        let settings = setup.settings;
        let population = setup.population;
        // Every step is a sample (`cadence`), recorded or not.
        let interval = settings.dt_s;
        let entering: Vec<&Vehicle> = setup
            .events
            .iter()
            .filter_map(|e| match e {
                LaneEvent::CutIn { vehicle, .. } => Some(&**vehicle),
                LaneEvent::CutOut { .. } => None,
            })
            .collect();
        let n = population.len() + entering.len();
        let safety = SafetyConfig::new(setup.ttc_threshold_s, interval)?
            .with_spacing_bounds(setup.spacing_min_m, setup.spacing_max_m)?;
        // Amplitude: the DFT bin at the leader's sine over the last whole periods (a quarter
        // of those that fit), else half the peak-to-peak speed after the first disturbance.
        // The window is whole periods of the forcing in time, not of the recorded grid: the
        // least-squares fit is exact on any uniform grid, so every step serves it.
        let t_end = settings.steps as f64 * settings.dt_s;
        let sine = setup.leader.and_then(|l| l.sine());
        let config = match sine {
            Some((_, omega, start, end)) => {
                let end = end.unwrap_or(t_end).min(t_end);
                DftWindow::last_quarter(omega, start, end)
                    .ok()
                    .map(|w| AmplitudeConfig::dft(w, interval))
            }
            None => None,
        };
        let config = config.unwrap_or_else(|| {
            let start = setup
                .leader
                .and_then(|l| l.first_start_s())
                .into_iter()
                .chain(setup.overrides.iter().map(|d| d.start_s))
                .fold(f64::INFINITY, f64::min);
            AmplitudeConfig::peak_to_peak(if start.is_finite() { start } else { 0.0 }, interval)
        });
        // Open road: amplification is relative to the leader. On a ring, to the dip the
        // first disturbance alone imposes (stopgo_metrics::ring_reference_mps).
        let road = if population.is_open_road() {
            Road::Open
        } else {
            Road::Ring {
                reference_mps: setup
                    .overrides
                    .first()
                    .and_then(|d| ring_reference_mps(d.accel_mps2, d.duration_s)),
            }
        };
        let amplitude = config.with_reference_vehicle(0);
        let mut metrics = MetricSetConfig::safety(safety)
            // Whether a wave is still there at the end: the last quarter of the run.
            .with_speed_range_from(0.75 * t_end)
            .on(road);
        // Amplitude settings that do not fit the run (a window it cannot fill) leave the
        // amplitudes unknown rather than refusing the run.
        if amplitude.validate(n).is_ok() {
            metrics = metrics.with_amplitude(amplitude);
        }
        let offset = usize::from(population.is_open_road());
        let static_rows = population
            .vehicles
            .iter()
            .chain(entering.iter().copied())
            .enumerate()
            .skip(offset)
            .map(|(i, v)| {
                let (model, alpha_per_s, tau_s) = match v.driver {
                    Driver::Hdv(m) => (m.name(), m.alpha_per_s(), Some(m.tau_s())),
                    Driver::Cav(c) => (c.name(), None, None),
                    Driver::Leader => ("leader", None, None),
                };
                StaticRow {
                    vehicle: i,
                    kind: v.kind,
                    model,
                    alpha_per_s,
                    tau_s,
                    linked: v.v2v.is_some() && matches!(v.driver, Driver::Cav(_)),
                }
            })
            .collect();
        Ok(SummaryObserver {
            metrics: MetricSet::new(metrics, n)?,
            collisions: Vec::new(),
            fallbacks: vec![(0, 0.0, None); n],
            static_rows,
            scenario: settings.scenario_name.clone(),
            seed: settings.seed,
            dt_s: settings.dt_s,
            v_star_mps: population.v_star_mps,
            n,
            summary: None,
        })
    }

    /// Whether the summary is best run on a thread of its own
    /// ([`Background`](crate::background::Background)). Below
    /// [`PARALLEL_VEHICLES`] its metrics are serial arithmetic that another core can overlap
    /// with the run. From there on the accumulators split each sample between rayon's threads,
    /// where the run has just left the data; a thread of its own would add a copy of every
    /// frame and a third thread to share two cores (docs/performance.md has the figures).
    pub fn wants_thread(&self) -> bool {
        self.n < PARALLEL_VEHICLES
    }

    /// The summary, once the run has finished.
    pub fn summary(&self) -> Option<&Summary> {
        self.summary.as_ref()
    }

    /// Takes the summary out.
    pub fn into_summary(self) -> Option<Summary> {
        self.summary
    }
}

impl Observer for SummaryObserver {
    fn cadence(&self) -> Cadence {
        Cadence::EveryStep
    }

    fn reads(&self) -> FrameFields {
        FrameFields {
            x: false,
            v: true,
            a: false,
            spacing: true,
            gap: true,
        }
    }

    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let sample = Sample {
            speed_mps: f.v_mps,
            spacing_m: f.spacing_m,
            gap_m: f.gap_m,
        };
        self.metrics
            .observe(f.t_s, &sample, f.predecessor)
            .map_err(ObserverError::from)
    }

    fn event(&mut self, e: &RunEvent) -> Result<(), ObserverError> {
        match *e {
            RunEvent::Collision {
                t_s,
                follower,
                leader,
                ..
            } => self.collisions.push(CollisionSummary {
                t_s,
                follower,
                leader,
            }),
            RunEvent::Fallback {
                t_s,
                vehicle,
                started,
            } => {
                if let Some(f) = self.fallbacks.get_mut(vehicle) {
                    match (started, f.2) {
                        (true, None) => *f = (f.0 + 1, f.1, Some(t_s)),
                        (false, Some(from)) => *f = (f.0, f.1 + (t_s - from), None),
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        let report = self.metrics.report();
        let (safety, amp) = (&report.safety, &report.amplitude);
        // A fallback still on at the end counts until then.
        let fallbacks: Vec<(u64, f64)> = self
            .fallbacks
            .iter()
            .map(|&(c, s, open)| (c, s + open.map_or(0.0, |from| end.t_end_s - from)))
            .collect();
        let any_linked = self.static_rows.iter().any(|r| r.linked);
        let vehicles = self
            .static_rows
            .iter()
            .map(
                |&StaticRow {
                     vehicle: i,
                     kind,
                     model,
                     alpha_per_s: alpha,
                     tau_s: tau,
                     linked,
                 }| {
                    let s = &safety.vehicles[i];
                    let a = amp.as_ref().map(|a| a.vehicles[i]);
                    VehicleSummary {
                        vehicle: i,
                        kind,
                        model,
                        alpha_per_s: alpha,
                        tau_s: tau,
                        min_spacing_m: s.min_spacing_m,
                        max_spacing_m: s.max_spacing_m,
                        min_gap_m: s.min_gap_m,
                        min_ttc_s: s.min_ttc_s,
                        tet_s: s.tet_s,
                        tit_s2: s.tit_s2,
                        drac_max_mps2: s.drac_max_mps2,
                        spacing_violations_s: s.spacing_violations_s,
                        speed_amplitude_mps: a.and_then(|a| a.speed_amplitude_mps),
                        amplification: a.and_then(|a| a.amplification),
                        v2v_fallbacks: linked.then_some(fallbacks[i].0),
                        v2v_fallback_s: linked.then_some(fallbacks[i].1),
                    }
                },
            )
            .collect();
        let vehicle_steps = self.n as f64 * end.steps as f64;
        self.summary = Some(Summary {
            scenario: self.scenario.clone(),
            seed: self.seed,
            steps: end.steps,
            dt_s: self.dt_s,
            wall_s: end.wall_s,
            vehicle_steps_per_s: if end.wall_s > 0.0 {
                vehicle_steps / end.wall_s
            } else {
                0.0
            },
            collided: !self.collisions.is_empty() || safety.collided,
            ttc_threshold_s: safety.ttc_threshold_s,
            tet_s: safety.tet_s,
            tit_s2: safety.tit_s2,
            min_ttc_s: safety.min_ttc_s,
            min_gap_m: safety.min_gap_m,
            end: end.reason.as_str(),
            t_end_s: end.t_end_s,
            equilibrium_speed_mps: self.v_star_mps,
            collisions: self.collisions.clone(),
            max_amplification: amp
                .as_ref()
                .and_then(|a| a.string_stability.max_amplification),
            string_stable: amp.as_ref().and_then(|a| a.string_stability.string_stable),
            amplitude_method: match amp.as_ref().map(|a| a.method) {
                Some(AmplitudeKind::Dft) => "dft",
                _ => "peak_to_peak",
            },
            late_speed_amplitude_mps: report.largest_half_range_mps,
            v2v_fallbacks: any_linked.then(|| fallbacks.iter().map(|f| f.0).sum()),
            v2v_fallback_s: any_linked.then(|| fallbacks.iter().map(|f| f.1).sum()),
            vehicles,
        });
        Ok(())
    }

    fn start(&mut self, _info: &RunInfo<'_>) -> Result<(), ObserverError> {
        Ok(())
    }
}
