//! The radio link between the vehicles: latency with jitter, random drops and scheduled
//! outages.
//!
//! A message sent at `t_s` is either lost or arrives at `t_s + L`, with the latency `L` drawn
//! from a log-normal distribution of the configured mean (75 ms, the Wi-Fi latency measured in
//! the paper) and standard deviation (the jitter), floored at `min_latency_s`. The log-normal is
//! positive and right-skewed like measured network latency, and its mean is exactly the
//! configured one (the floor only matters for extreme configurations). Because each message has
//! its own latency, messages may arrive out of the order they were sent in; with `in_order` set
//! the link behaves like an ordered transport and a message never arrives before one sent
//! earlier (head-of-line blocking).
//!
//! A message is lost
//! * with probability `drop_probability`, independently of the others;
//! * if any part of its flight `[t_s, t_s + L]` overlaps an outage `[start, end)` (the radio is
//!   down: nothing is sent, and what is in the air is lost);
//! * if `capacity` messages are already in flight.
//!
//! With probability `duplicate_probability` a delivered message is delivered twice (a link-layer
//! retransmission whose acknowledgement was lost); the copy has its own latency and the same
//! sequence number, and is lost independently to outages and a full buffer.
//!
//! [`Link::poll`] hands out the messages whose arrival time has come, in order of arrival
//! (ties in order of sending). The generator is seeded, so a run is reproducible; the in-flight
//! buffer is allocated once at construction.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::gauss;
use crate::estimation::error::{ConfigError, check_non_negative, check_positive};

/// A time window during which the link is down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outage {
    /// Start (s).
    pub start: f64,
    /// End (s), exclusive.
    pub end: f64,
}

impl Outage {
    /// Whether the window overlaps the closed interval `[a, b]`.
    fn overlaps(&self, a: f64, b: f64) -> bool {
        a < self.end && b >= self.start
    }
}

/// Configuration of one direction of the link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkConfig {
    /// Mean latency (s); 75 ms.
    pub mean_latency_s: f64,
    /// Standard deviation of the latency, the jitter (s); 0 for a fixed latency.
    pub latency_std_s: f64,
    /// Smallest latency (s).
    pub min_latency_s: f64,
    /// Probability that a message is lost, in `[0, 1]`.
    pub drop_probability: f64,
    /// Probability that a message that got through is delivered a second time, in `[0, 1]`.
    pub duplicate_probability: f64,
    /// Scheduled outages.
    pub outages: Vec<Outage>,
    /// Whether messages arrive in the order they were sent.
    pub in_order: bool,
    /// Most messages in flight; more are dropped.
    pub capacity: usize,
}

impl Default for LinkConfig {
    /// 75 ms mean latency, 20 ms jitter, 1 % drops, no duplicates, no outage, unordered, 256
    /// in flight.
    fn default() -> Self {
        Self {
            mean_latency_s: 0.075,
            latency_std_s: 0.02,
            min_latency_s: 0.001,
            drop_probability: 0.01,
            duplicate_probability: 0.0,
            outages: Vec::new(),
            in_order: false,
            capacity: 256,
        }
    }
}

impl LinkConfig {
    /// A perfect link: no latency, jitter or loss (for tests and ablations).
    pub fn ideal() -> Self {
        Self {
            mean_latency_s: 0.0,
            latency_std_s: 0.0,
            min_latency_s: 0.0,
            drop_probability: 0.0,
            ..Self::default()
        }
    }

    /// Checks every field and their relations.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("mean_latency_s", self.mean_latency_s)?;
        check_non_negative("latency_std_s", self.latency_std_s)?;
        check_non_negative("min_latency_s", self.min_latency_s)?;
        check_non_negative("drop_probability", self.drop_probability)?;
        if self.drop_probability > 1.0 {
            return Err(ConfigError::Inconsistent {
                field: "drop_probability",
                reason: "must be at most 1",
            });
        }
        check_non_negative("duplicate_probability", self.duplicate_probability)?;
        if self.duplicate_probability > 1.0 {
            return Err(ConfigError::Inconsistent {
                field: "duplicate_probability",
                reason: "must be at most 1",
            });
        }
        if self.latency_std_s > 0.0 && self.mean_latency_s == 0.0 {
            return Err(ConfigError::Inconsistent {
                field: "latency_std_s",
                reason: "jitter needs a positive mean latency",
            });
        }
        for o in &self.outages {
            if !(o.start.is_finite() && o.end.is_finite()) {
                return Err(ConfigError::NonFinite { field: "outages" });
            }
            if o.end <= o.start {
                return Err(ConfigError::Inconsistent {
                    field: "outages",
                    reason: "an outage must end after it starts",
                });
            }
        }
        check_positive("capacity", self.capacity as f64)?;
        Ok(())
    }
}

/// What happened to a message handed to [`Link::send`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SendOutcome {
    /// In flight; arrives at the given time (s).
    Queued {
        /// Arrival time (s).
        arrival: f64,
    },
    /// Lost at random.
    Dropped,
    /// Lost to an outage.
    Outage,
    /// Lost because `capacity` messages were in flight.
    Overflow,
}

/// A delivered message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivery<T> {
    /// Time at which it was sent (s).
    pub sent_at: f64,
    /// Time at which it arrived (s).
    pub arrived_at: f64,
    /// Sequence number (0 for the first message sent on this link).
    pub seq: u64,
    /// The message.
    pub payload: T,
}

/// Counters of a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Messages handed to `send`.
    pub sent: u64,
    /// Messages delivered by `poll`.
    pub delivered: u64,
    /// Lost at random.
    pub dropped: u64,
    /// Lost to outages.
    pub lost_to_outage: u64,
    /// Lost to a full buffer.
    pub overflowed: u64,
    /// Extra copies put in flight.
    pub duplicated: u64,
    /// Delivered after a message that was sent later.
    pub reordered: u64,
}

/// One direction of the link, carrying messages of type `T`.
#[derive(Debug, Clone)]
pub struct Link<T> {
    config: LinkConfig,
    // log-normal parameters of the latency
    mu: f64,
    sigma: f64,
    in_flight: Vec<Delivery<T>>,
    rng: StdRng,
    next_seq: u64,
    last_arrival: f64,
    last_delivered_seq: Option<u64>,
    stats: LinkStats,
}

impl<T: Copy> Link<T> {
    /// A link with the given configuration and seed.
    pub fn new(config: LinkConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        let (m, s) = (config.mean_latency_s, config.latency_std_s);
        let (mu, sigma) = if m > 0.0 {
            let s2 = (1.0 + (s / m).powi(2)).ln();
            (m.ln() - 0.5 * s2, s2.sqrt())
        } else {
            (f64::NEG_INFINITY, 0.0)
        };
        Ok(Self {
            in_flight: Vec::with_capacity(config.capacity),
            mu,
            sigma,
            config,
            rng: StdRng::seed_from_u64(seed),
            next_seq: 0,
            last_arrival: f64::NEG_INFINITY,
            last_delivered_seq: None,
            stats: LinkStats::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LinkConfig {
        &self.config
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Messages in flight.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    /// Whether the link is down at `t` (inside a scheduled outage).
    pub fn is_down(&self, t: f64) -> bool {
        self.config.outages.iter().any(|o| o.overlaps(t, t))
    }

    /// Sends `payload` at time `t`. The random numbers drawn per message do not depend on the
    /// outcome, so the latency of one message does not depend on whether others were lost.
    pub fn send(&mut self, t: f64, payload: T) -> SendOutcome {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.stats.sent += 1;
        let u_drop: f64 = self.rng.random();
        let u_dup: f64 = self.rng.random();
        let latency = self.draw_latency();
        let dup_latency = self.draw_latency();
        if u_drop < self.config.drop_probability {
            self.stats.dropped += 1;
            return SendOutcome::Dropped;
        }
        let outcome = self.enqueue(t, latency, seq, payload);
        if let SendOutcome::Queued { .. } = outcome
            && u_dup < self.config.duplicate_probability
            && let SendOutcome::Queued { .. } = self.enqueue(t, dup_latency, seq, payload)
        {
            self.stats.duplicated += 1;
        }
        outcome
    }

    fn draw_latency(&mut self) -> f64 {
        let n = gauss(&mut self.rng);
        let latency = if self.mu.is_finite() {
            (self.mu + self.sigma * n).exp()
        } else {
            0.0
        };
        latency.max(self.config.min_latency_s)
    }

    fn enqueue(&mut self, t: f64, latency: f64, seq: u64, payload: T) -> SendOutcome {
        let mut arrival = t + latency;
        if self.config.in_order {
            arrival = arrival.max(self.last_arrival);
        }
        if self.config.outages.iter().any(|o| o.overlaps(t, arrival)) {
            self.stats.lost_to_outage += 1;
            return SendOutcome::Outage;
        }
        if self.in_flight.len() >= self.config.capacity {
            self.stats.overflowed += 1;
            return SendOutcome::Overflow;
        }
        self.last_arrival = arrival;
        self.in_flight.push(Delivery {
            sent_at: t,
            arrived_at: arrival,
            seq,
            payload,
        });
        SendOutcome::Queued { arrival }
    }

    /// The next message that has arrived by time `t` (earliest arrival first, ties by sequence
    /// number), or `None`. Call until `None` to drain.
    pub fn poll(&mut self, t: f64) -> Option<Delivery<T>> {
        let mut best: Option<usize> = None;
        for (i, m) in self.in_flight.iter().enumerate() {
            if m.arrived_at > t {
                continue;
            }
            let better = match best {
                None => true,
                Some(b) => {
                    let o = &self.in_flight[b];
                    (m.arrived_at, m.seq) < (o.arrived_at, o.seq)
                }
            };
            if better {
                best = Some(i);
            }
        }
        let d = self.in_flight.swap_remove(best?);
        self.stats.delivered += 1;
        if let Some(last) = self.last_delivered_seq
            && d.seq < last
        {
            self.stats.reordered += 1;
        }
        self.last_delivered_seq = Some(self.last_delivered_seq.map_or(d.seq, |l| l.max(d.seq)));
        Some(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sends one message every 10 ms for `n` messages, polling every 1 ms; returns the
    /// deliveries in the order they were handed out.
    fn exercise(link: &mut Link<u64>, n: u64) -> Vec<Delivery<u64>> {
        let mut out = Vec::new();
        let end_ms = n * 10 + 2000;
        for ms in 0..end_ms {
            let t = ms as f64 * 1e-3;
            if ms % 10 == 0 && ms / 10 < n {
                link.send(t, ms / 10);
            }
            while let Some(d) = link.poll(t) {
                assert!(d.arrived_at <= t + 1e-12);
                out.push(d);
            }
        }
        out
    }

    #[test]
    fn mean_latency_jitter_and_drop_rate_are_as_configured() {
        let cfg = LinkConfig {
            drop_probability: 0.05,
            ..LinkConfig::default()
        };
        let mut link = Link::new(cfg.clone(), 2024).unwrap();
        let n = 20_000u64;
        let out = exercise(&mut link, n);
        let stats = link.stats();
        assert_eq!(stats.sent, n);
        assert_eq!(stats.delivered as usize, out.len());
        assert_eq!(stats.delivered + stats.dropped, n);
        let lat: Vec<f64> = out.iter().map(|d| d.arrived_at - d.sent_at).collect();
        let mean = lat.iter().sum::<f64>() / lat.len() as f64;
        let sd = (lat.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lat.len() as f64).sqrt();
        // standard error of the mean: 20 ms / sqrt(19 000) ≈ 0.15 ms; the 1 ms polling grid
        // delays nothing (arrival times are exact), so the mean is within 1 ms
        assert!((mean - 0.075).abs() < 1e-3, "mean latency {mean}");
        assert!((sd - 0.02).abs() < 2e-3, "jitter {sd}");
        let rate = stats.dropped as f64 / n as f64;
        // binomial σ = sqrt(0.05·0.95/20 000) ≈ 0.0015; 4σ
        assert!((rate - 0.05).abs() < 0.006, "drop rate {rate}");
        // with 10 ms between messages and 20 ms jitter, some overtake others
        assert!(stats.reordered > 0);
        // delivered in order of arrival
        assert!(out.windows(2).all(|w| w[0].arrived_at <= w[1].arrived_at));
    }

    #[test]
    fn duplicates_come_at_their_rate_with_the_same_sequence_number() {
        let cfg = LinkConfig {
            drop_probability: 0.0,
            duplicate_probability: 0.1,
            ..LinkConfig::default()
        };
        let mut link = Link::new(cfg, 8).unwrap();
        let n = 20_000;
        let out = exercise(&mut link, n);
        let s = link.stats();
        assert_eq!(out.len() as u64, n + s.duplicated);
        let rate = s.duplicated as f64 / n as f64;
        // binomial σ = sqrt(0.1·0.9/20 000) ≈ 0.002; 4σ
        assert!((rate - 0.1).abs() < 0.008, "duplicate rate {rate}");
        let mut seen = vec![0u32; n as usize];
        for d in &out {
            assert_eq!(
                d.payload, d.seq,
                "a copy carries the original's sequence number"
            );
            seen[d.seq as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1 || c == 2));
        assert_eq!(
            seen.iter().filter(|&&c| c == 2).count() as u64,
            s.duplicated
        );
    }

    #[test]
    fn in_order_link_never_reorders() {
        let cfg = LinkConfig {
            in_order: true,
            ..LinkConfig::default()
        };
        let mut link = Link::new(cfg, 1).unwrap();
        let out = exercise(&mut link, 5000);
        assert_eq!(link.stats().reordered, 0);
        assert!(out.windows(2).all(|w| w[0].seq < w[1].seq));
    }

    #[test]
    fn outages_lose_everything_that_flies_through_them() {
        let cfg = LinkConfig {
            drop_probability: 0.0,
            outages: vec![Outage {
                start: 5.0,
                end: 7.0,
            }],
            ..LinkConfig::default()
        };
        let mut link = Link::new(cfg, 7).unwrap();
        let out = exercise(&mut link, 1200); // 12 s
        assert!(link.is_down(6.0) && !link.is_down(7.0) && !link.is_down(4.99));
        for d in &out {
            assert!(d.arrived_at < 5.0 || d.sent_at >= 7.0, "{d:?}");
        }
        // everything sent well before or after arrived
        let before = out.iter().filter(|d| d.sent_at < 4.5).count();
        let after = out.iter().filter(|d| d.sent_at >= 7.0).count();
        assert_eq!(before, 450);
        assert_eq!(after, 500);
        assert!(link.stats().lost_to_outage >= 200);
        assert_eq!(link.stats().dropped, 0);
    }

    #[test]
    fn ideal_link_delivers_at_once_and_capacity_is_enforced() {
        let mut link = Link::new(LinkConfig::ideal(), 0).unwrap();
        assert_eq!(link.send(1.0, 7u8), SendOutcome::Queued { arrival: 1.0 });
        let d = link.poll(1.0).unwrap();
        assert_eq!((d.payload, d.sent_at, d.arrived_at), (7, 1.0, 1.0));
        assert!(link.poll(1.0).is_none());

        let cfg = LinkConfig {
            capacity: 2,
            drop_probability: 0.0,
            ..LinkConfig::default()
        };
        let mut link = Link::new(cfg, 0).unwrap();
        assert!(matches!(link.send(0.0, 1u8), SendOutcome::Queued { .. }));
        assert!(matches!(link.send(0.0, 2u8), SendOutcome::Queued { .. }));
        assert_eq!(link.send(0.0, 3u8), SendOutcome::Overflow);
        assert_eq!(link.in_flight(), 2);
        assert!(
            link.poll(0.0).is_none(),
            "nothing arrives before its latency"
        );
    }

    #[test]
    fn same_seed_same_deliveries() {
        let mut a = Link::new(LinkConfig::default(), 99).unwrap();
        let mut b = Link::new(LinkConfig::default(), 99).unwrap();
        let mut c = Link::new(LinkConfig::default(), 100).unwrap();
        let (x, y, z) = (
            exercise(&mut a, 2000),
            exercise(&mut b, 2000),
            exercise(&mut c, 2000),
        );
        assert_eq!(x, y);
        assert_ne!(x, z);
    }

    #[test]
    fn rejects_bad_config() {
        let bad = [
            LinkConfig {
                drop_probability: 1.5,
                ..LinkConfig::default()
            },
            LinkConfig {
                mean_latency_s: -0.1,
                ..LinkConfig::default()
            },
            LinkConfig {
                outages: vec![Outage {
                    start: 2.0,
                    end: 1.0,
                }],
                ..LinkConfig::default()
            },
            LinkConfig {
                capacity: 0,
                ..LinkConfig::default()
            },
        ];
        for cfg in bad {
            assert!(Link::<u8>::new(cfg, 0).is_err());
        }
    }
}
