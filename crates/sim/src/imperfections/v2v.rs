//! V2V messages for CACC (`cacc`, `cacc_multi`): a message rate, a latency
//! (`comm_delay_s`), a lossy channel (independent or Gilbert–Elliott bursts) and a timeout
//! after which the CAV falls back to its ACC law.
//!
//! A linked CAV's predecessor sends a message at each send instant `k / rate_hz`, carrying
//! what the CACC reads over V2V: the predecessor's acceleration (and, for `cacc_multi`, the
//! speed of the vehicle n ahead). Send instants are taken at the step boundary where they fall
//! (one message per step at most), and the message holds the values at that boundary (the
//! first evaluation at that point records them). It is received `comm_delay_s` later, at the
//! first step boundary at or after that time and at least one step later, unless the channel
//! loses it; the CAV holds the last received values (zero-order hold). When no message has
//! been received for more than `timeout_s`, the CAV drops the feed-forward (the held
//! acceleration reads 0 and the speed ahead reads its predecessor's: exactly its ACC law)
//! until a message arrives again. Everything changes at step boundaries only, so every
//! stage of one step sees the same held values.
//!
//! Losses: one seeded stream per receiving vehicle (`ChaCha8Rng::seed_from_u64(seed ^ SALT)`
//! on stream `id`, the vehicle's id), one uniform draw per message for the loss and, for Gilbert–Elliott,
//! one for the state's transition after it; the channel starts in its stationary state.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mixed into the run's seed so that the channels are not the population's generator or the
/// drivers' noise.
const SALT: u64 = 0x7632_765f_6c6f_7373;

/// How messages are lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LossModel {
    /// Each message lost independently with probability `p`.
    Bernoulli {
        /// Loss probability per message, in [0, 1].
        p: f64,
    },
    /// Gilbert–Elliott two-state channel (Gilbert 1960, Elliott 1963): a Markov chain of a
    /// good and a bad state, stepped once per message, each state losing messages with its
    /// own probability. Stationary loss rate `π_b·loss_bad + (1 − π_b)·loss_good`,
    /// `π_b = p_good_to_bad / (p_good_to_bad + p_bad_to_good)`; mean bad spell
    /// `1 / p_bad_to_good` messages.
    GilbertElliott {
        /// Probability of going from good to bad after a message, in [0, 1].
        p_good_to_bad: f64,
        /// Probability of going from bad to good after a message, in [0, 1].
        p_bad_to_good: f64,
        /// Loss probability in the good state, in [0, 1] (default 0).
        loss_good: f64,
        /// Loss probability in the bad state, in [0, 1] (default 1).
        loss_bad: f64,
    },
}

impl LossModel {
    /// The long-run fraction of messages lost.
    pub fn stationary_loss(&self) -> f64 {
        match *self {
            LossModel::Bernoulli { p } => p,
            LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            } => {
                let pi_bad = bad_share(p_good_to_bad, p_bad_to_good);
                pi_bad * loss_bad + (1.0 - pi_bad) * loss_good
            }
        }
    }

    /// The probabilities, named as in the file, for the checks.
    pub fn probabilities(&self) -> Vec<(&'static str, f64)> {
        match *self {
            LossModel::Bernoulli { p } => vec![("bernoulli.p", p)],
            LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            } => vec![
                ("gilbert_elliott.p_good_to_bad", p_good_to_bad),
                ("gilbert_elliott.p_bad_to_good", p_bad_to_good),
                ("gilbert_elliott.loss_good", loss_good),
                ("gilbert_elliott.loss_bad", loss_bad),
            ],
        }
    }
}

/// π_bad; a chain that never moves (both 0) stays good.
fn bad_share(p_gb: f64, p_bg: f64) -> f64 {
    if p_gb + p_bg > 0.0 {
        p_gb / (p_gb + p_bg)
    } else {
        0.0
    }
}

/// A CACC group's V2V link (`vehicles[].v2v`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V2vLink {
    /// Messages per second from the predecessor (> 0).
    pub rate_hz: f64,
    /// How messages are lost (default: none).
    pub loss: Option<LossModel>,
    /// Falls back to the ACC law when no message has arrived for longer than this, s (≥ 0;
    /// default: never).
    pub timeout_s: Option<f64>,
}

/// One lossy channel with its own stream.
#[derive(Debug, Clone)]
pub struct Channel {
    model: Option<LossModel>,
    rng: ChaCha8Rng,
    bad: bool,
}

impl Channel {
    /// The channel into `vehicle`, in its stationary state.
    pub fn new(model: Option<LossModel>, seed: u64, vehicle: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SALT);
        rng.set_stream(vehicle as u64);
        let bad = match model {
            Some(LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                ..
            }) => rng.random::<f64>() < bad_share(p_good_to_bad, p_bad_to_good),
            _ => false,
        };
        Channel { model, rng, bad }
    }

    /// Whether the next message is lost (and the chain's step after it).
    pub fn lost(&mut self) -> bool {
        match self.model {
            None => false,
            Some(LossModel::Bernoulli { p }) => self.rng.random::<f64>() < p,
            Some(LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            }) => {
                let p = if self.bad { loss_bad } else { loss_good };
                let lost = self.rng.random::<f64>() < p;
                let flip = if self.bad {
                    p_bad_to_good
                } else {
                    p_good_to_bad
                };
                if self.rng.random::<f64>() < flip {
                    self.bad = !self.bad;
                }
                lost
            }
        }
    }
}

/// What a linked CAV reads over V2V in this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Held {
    /// The predecessor's acceleration as last received (0 in fallback), m/s².
    pub accel_mps2: f64,
    /// The speed of the vehicle n ahead as last received (`cacc_multi`), m/s; NaN in
    /// fallback: read the predecessor's instead.
    pub speed_n_ahead_mps: f64,
}

/// A fallback starting or ending (for the summary and the log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallbackChange {
    /// The vehicle (its number in the run).
    pub vehicle: usize,
    /// True: it starts; false: messages are back.
    pub started: bool,
}

#[derive(Debug, Clone)]
struct Receiver {
    follower: usize,
    /// The vehicle n ahead that `speed_n_ahead` is of (`cacc_multi`), n ≥ 1.
    ahead: usize,
    channel: Channel,
    /// Send instants are `k / rate_hz`; the next k.
    next_send: u64,
    rate_hz: f64,
    latency_s: f64,
    timeout_s: f64,
    /// (receive time, acceleration, speed ahead), sent and not yet received.
    in_flight: VecDeque<(f64, f64, f64)>,
    last_rx_s: f64,
    received: (f64, f64),
    fallback: bool,
}

/// Every linked CAV of a run.
#[derive(Debug, Clone)]
pub struct V2v {
    /// Per follower (state order): what it reads (unused for those without a link).
    held: Vec<Held>,
    linked: Vec<bool>,
    receivers: Vec<Receiver>,
    offset: usize,
    dt_s: f64,
    steps: u64,
    /// A send instant fell on the current boundary: the next evaluation records the values.
    sample_due: bool,
}

/// One linked vehicle, as the caller describes it.
#[derive(Debug, Clone, Copy)]
pub struct LinkedVehicle {
    /// Its slot in the lane.
    pub vehicle: usize,
    /// Its id (its channel's key).
    pub id: usize,
    pub link: V2vLink,
    pub comm_delay_s: f64,
    /// Vehicles ahead whose speed it reads (1 for `cacc`).
    pub ahead: usize,
    /// The equilibrium speed the history holds, m/s (the first held message's).
    pub v_star_mps: f64,
}

impl V2v {
    /// `followers` followers, the first being vehicle `offset`.
    pub fn new(
        followers: usize,
        offset: usize,
        linked: &[LinkedVehicle],
        seed: u64,
        dt_s: f64,
    ) -> Self {
        let mut held = vec![Held::default(); followers];
        let mut is_linked = vec![false; followers];
        let receivers = linked
            .iter()
            .map(|l| {
                let follower = l.vehicle - offset;
                is_linked[follower] = true;
                // The history is equilibrium motion: a message of it arrived at t = 0.
                held[follower] = Held {
                    accel_mps2: 0.0,
                    speed_n_ahead_mps: l.v_star_mps,
                };
                Receiver {
                    follower,
                    ahead: l.ahead.max(1),
                    channel: Channel::new(l.link.loss, seed, l.id),
                    next_send: 0,
                    rate_hz: l.link.rate_hz,
                    latency_s: l.comm_delay_s,
                    timeout_s: l.link.timeout_s.unwrap_or(f64::INFINITY),
                    in_flight: VecDeque::new(),
                    last_rx_s: 0.0,
                    received: (0.0, l.v_star_mps),
                    fallback: false,
                }
            })
            .collect();
        V2v {
            held,
            linked: is_linked,
            receivers,
            offset,
            dt_s,
            steps: 0,
            sample_due: true,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.receivers.is_empty()
    }

    /// As if `steps` steps had been taken (a part created at a lane event).
    pub(crate) fn at_step(mut self, steps: u64) -> Self {
        self.steps = steps;
        self
    }

    /// The links after a lane event (`linked`: the linked vehicles of the new lane, by slot):
    /// a kept receiver keeps its channel, held values and timeout; one whose predecessor
    /// changed re-links (the old sender's messages in flight are dropped, and it has no
    /// feed-forward until the new sender's first message arrives); an entering CACC gets a
    /// channel keyed by its id, its first message at the next send instant.
    pub(crate) fn relane(&mut self, lane: &super::Relane<'_>, linked: &[LinkedVehicle], seed: u64) {
        let followers = lane.from.len();
        let t = self.steps as f64 * self.dt_s;
        let eps = 1e-9 * self.dt_s;
        let mut old: Vec<Option<Receiver>> = Vec::new();
        for r in self.receivers.drain(..) {
            if old.len() <= r.follower {
                old.resize_with(r.follower + 1, || None);
            }
            let f = r.follower;
            old[f] = Some(r);
        }
        let none = Held {
            accel_mps2: 0.0,
            speed_n_ahead_mps: f64::NAN,
        };
        let mut held = vec![Held::default(); followers];
        let mut is_linked = vec![false; followers];
        for l in linked {
            let k = l.vehicle - self.offset;
            let kept = lane.from[k].and_then(|o| old.get_mut(o).and_then(Option::take));
            let r = match kept {
                Some(mut r) => {
                    held[k] = self.held[r.follower];
                    r.follower = k;
                    if lane.new_predecessor[k] {
                        r.in_flight.clear();
                        r.received = (0.0, f64::NAN);
                        held[k] = none;
                    }
                    r
                }
                None => {
                    let mut next_send = (t * l.link.rate_hz).floor() as u64;
                    while (next_send as f64) / l.link.rate_hz < t - eps {
                        next_send += 1;
                    }
                    held[k] = none;
                    Receiver {
                        follower: k,
                        ahead: l.ahead.max(1),
                        channel: Channel::new(l.link.loss, seed, l.id),
                        next_send,
                        rate_hz: l.link.rate_hz,
                        latency_s: l.comm_delay_s,
                        timeout_s: l.link.timeout_s.unwrap_or(f64::INFINITY),
                        in_flight: VecDeque::new(),
                        last_rx_s: t,
                        received: (0.0, f64::NAN),
                        fallback: false,
                    }
                }
            };
            is_linked[k] = true;
            self.receivers.push(r);
        }
        self.held = held;
        self.linked = is_linked;
    }

    /// Per follower: whether it reads V2V through this link.
    pub fn linked(&self) -> &[bool] {
        &self.linked
    }

    /// Per follower, what it reads in this step.
    pub fn held(&self) -> &[Held] {
        &self.held
    }

    /// Whether the current evaluation should record the messages of this boundary.
    pub fn sample_due(&self) -> bool {
        self.sample_due
    }

    /// The vehicle whose speed follower `k`'s messages carry, and the sender (its
    /// predecessor) of each due message, through `values(vehicle_ahead, n) -> (accel of the
    /// predecessor, speed of vehicle n ahead)`.
    pub fn record(&mut self, mut values: impl FnMut(usize, usize) -> (f64, f64)) {
        if !self.sample_due {
            return;
        }
        self.sample_due = false;
        let t = self.steps as f64 * self.dt_s;
        for r in &mut self.receivers {
            // Sends due at this boundary: instants in (t − dt, t] (at most one per step).
            let due = r.next_send as f64 / r.rate_hz <= t + 1e-9 * self.dt_s;
            if !due {
                continue;
            }
            while r.next_send as f64 / r.rate_hz <= t + 1e-9 * self.dt_s {
                r.next_send += 1;
            }
            if r.channel.lost() {
                continue;
            }
            let (a, v) = values(r.follower + self.offset, r.ahead);
            r.in_flight.push_back((t + r.latency_s, a, v));
        }
    }

    /// Moves to the next step boundary: delivers the messages due, starts and ends
    /// fallbacks (pushed to `changes`), and asks for the next send's values.
    pub fn advance(&mut self, changes: &mut Vec<FallbackChange>) {
        self.steps += 1;
        let t = self.steps as f64 * self.dt_s;
        let eps = 1e-9 * self.dt_s;
        for r in &mut self.receivers {
            while let Some(&(rx, a, v)) = r.in_flight.front() {
                if rx > t + eps {
                    break;
                }
                r.in_flight.pop_front();
                r.received = (a, v);
                r.last_rx_s = t;
            }
            let fallback = t - r.last_rx_s > r.timeout_s + eps;
            if fallback != r.fallback {
                r.fallback = fallback;
                changes.push(FallbackChange {
                    vehicle: r.follower + self.offset,
                    started: fallback,
                });
            }
            self.held[r.follower] = if fallback {
                Held {
                    accel_mps2: 0.0,
                    speed_n_ahead_mps: f64::NAN,
                }
            } else {
                Held {
                    accel_mps2: r.received.0,
                    speed_n_ahead_mps: r.received.1,
                }
            };
        }
        self.sample_due = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loss_rate(model: LossModel, n: usize) -> (f64, f64) {
        let mut c = Channel::new(Some(model), 11, 3);
        let (mut lost, mut runs, mut in_run) = (0usize, 0usize, false);
        for _ in 0..n {
            let l = c.lost();
            lost += usize::from(l);
            if l && !in_run {
                runs += 1;
            }
            in_run = l;
        }
        (lost as f64 / n as f64, lost as f64 / runs.max(1) as f64)
    }

    #[test]
    fn bernoulli_loses_its_share() {
        // n = 10⁶, p = 0.1: the rate's sd is √(p(1−p)/n) = 3·10⁻⁴; the bound is ten of those.
        let (rate, _) = loss_rate(LossModel::Bernoulli { p: 0.1 }, 1_000_000);
        assert!((rate - 0.1).abs() < 3e-3, "{rate}");
    }

    #[test]
    fn gilbert_elliott_has_its_stationary_loss_and_burst_length() {
        // p_gb = 0.02, p_bg = 0.25, loss_bad = 1, loss_good = 0: π_b = 0.02/0.27 ≈ 0.0741,
        // bursts (bad spells) geometric with mean 1/p_bg = 4 messages. Over 4·10⁶ messages
        // (about 80 000 bursts) the rate's sd is about 3·10⁻⁴ and the mean burst's about
        // 0.012: the bounds are about eight of those.
        let m = LossModel::GilbertElliott {
            p_good_to_bad: 0.02,
            p_bad_to_good: 0.25,
            loss_good: 0.0,
            loss_bad: 1.0,
        };
        let want = 0.02 / 0.27;
        assert!((m.stationary_loss() - want).abs() < 1e-15);
        let (rate, burst) = loss_rate(m, 4_000_000);
        assert!((rate - want).abs() < 2.5e-3, "{rate} vs {want}");
        assert!((burst - 4.0).abs() < 0.1, "mean burst {burst} vs 4");
        // Lossy in both states: π_b·0.9 + π_g·0.05.
        let m = LossModel::GilbertElliott {
            p_good_to_bad: 0.1,
            p_bad_to_good: 0.3,
            loss_good: 0.05,
            loss_bad: 0.9,
        };
        let want = 0.25 * 0.9 + 0.75 * 0.05;
        let (rate, _) = loss_rate(m, 2_000_000);
        assert!((rate - want).abs() < 4e-3, "{rate} vs {want}");
    }

    #[test]
    fn a_timeout_counts_fallbacks_against_the_loss_pattern() {
        // Messages every step (10 Hz at dt 0.1 s), latency one step, all lost after the
        // first: from t = 0 (the history's message), the fallback starts at the first
        // boundary with t > timeout and never ends.
        let link = V2vLink {
            rate_hz: 10.0,
            loss: Some(LossModel::Bernoulli { p: 1.0 }),
            timeout_s: Some(0.35),
        };
        let mut v = V2v::new(
            2,
            1,
            &[LinkedVehicle {
                vehicle: 2,
                id: 2,
                link,
                comm_delay_s: 0.1,
                ahead: 1,
                v_star_mps: 20.0,
            }],
            1,
            0.1,
        );
        let mut changes = Vec::new();
        let mut started_at = None;
        for step in 1..=20 {
            v.record(|_, _| (1.0, 20.0));
            v.advance(&mut changes);
            if started_at.is_none() && !changes.is_empty() {
                started_at = Some(step);
            }
        }
        assert_eq!(started_at, Some(4));
        assert_eq!(
            changes,
            vec![FallbackChange {
                vehicle: 2,
                started: true
            }]
        );
        assert_eq!(v.held()[1].accel_mps2, 0.0);
        assert!(v.held()[1].speed_n_ahead_mps.is_nan());
    }
}
