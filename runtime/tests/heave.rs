//! Heave estimation against synthetic deck motion, paper Fig. 6 case: a 7 s wave sampled at
//! h = 0.05 s (20 Hz) into a buffer of M = 1000 samples, with noisy heights (σ = 0.05 m) and
//! vertical accelerations (σ = 0.05 m/s²).
//!
//! Bounds, at every re-estimation (once per second) from the moment the buffer holds two
//! periods: period within 2 % and amplitude within 5 % (the bounds); the deck height
//! predicted over the next 4 s (the vertical MPC's horizon, at 0.05 s steps) within 10 % of the
//! wave amplitude, and the deck's vertical velocity within 10 % of its amplitude `2πA/T`. The
//! prediction bounds follow from the first two: a 2 % period error is a phase error of
//! 2π·(4/7)·0.02 = 0.07 rad after 4 s, which with a 5 % amplitude error is ≈ 10 %.

mod common;

use common::Noise;
use mpcgen_runtime::estimation::*;
use std::f64::consts::TAU;

struct Wave {
    mean: f64,
    /// (amplitude m, period s, phase rad) of each sinusoid.
    parts: Vec<(f64, f64, f64)>,
}

impl Wave {
    fn height(&self, t: f64) -> f64 {
        self.mean
            + self
                .parts
                .iter()
                .map(|(a, p, x)| a * (TAU * t / p + x).sin())
                .sum::<f64>()
    }
    fn rate(&self, t: f64) -> f64 {
        self.parts
            .iter()
            .map(|(a, p, x)| a * TAU / p * (TAU * t / p + x).cos())
            .sum()
    }
    fn accel(&self, t: f64) -> f64 {
        -self
            .parts
            .iter()
            .map(|(a, p, x)| a * (TAU / p).powi(2) * (TAU * t / p + x).sin())
            .sum::<f64>()
    }
}

struct Stats {
    worst_period: f64,
    worst_amplitude: f64,
    worst_height: f64,
    worst_rate: f64,
    updates: usize,
}

/// Feeds `duration` s of samples; from `t_check` on, re-estimates once per second and records
/// the worst relative errors of the first component against `parts[0]`.
fn run(config: HeaveConfig, wave: &Wave, duration: f64, t_check: f64, seed: u64) -> Stats {
    let mut est = HeaveEstimator::new(config).unwrap();
    let mut noise = Noise::new(seed);
    let h = config.sample_period;
    let (a, period, _) = wave.parts[0];
    let rate_amp = TAU * a / period;
    let mut stats = Stats {
        worst_period: 0.0,
        worst_amplitude: 0.0,
        worst_height: 0.0,
        worst_rate: 0.0,
        updates: 0,
    };
    let mut horizon = [DeckPoint::default(); 81];
    let n = (duration / h).round() as usize;
    for i in 0..n {
        let t = i as f64 * h;
        est.push(HeaveSample {
            t,
            height: wave.height(t) + noise.gauss(config.sigma_height),
            vertical_accel: wave.accel(t) + noise.gauss(config.sigma_accel),
        })
        .unwrap();
        if t + 1e-9 < t_check || i % 20 != 0 {
            continue;
        }
        let e = *est.update().unwrap();
        let c = e.components()[0];
        stats.worst_period = stats.worst_period.max((c.period() - period).abs() / period);
        stats.worst_amplitude = stats.worst_amplitude.max((c.amplitude - a).abs() / a);
        est.predict(t, 0.05, &mut horizon).unwrap();
        for p in &horizon {
            stats.worst_height = stats
                .worst_height
                .max((p.height - wave.height(p.t)).abs() / a);
            stats.worst_rate = stats
                .worst_rate
                .max((p.vertical_velocity - wave.rate(p.t)).abs() / rate_amp);
        }
        stats.updates += 1;
    }
    stats
}

fn fig6_wave() -> Wave {
    Wave {
        mean: 1.2,
        parts: vec![(0.5, 7.0, 0.7)],
    }
}

#[test]
fn fig6_period_amplitude_and_deck_prediction() {
    let config = HeaveConfig::default();
    assert_eq!((config.sample_period, config.capacity), (0.05, 1000));
    // Two periods are 14 s; run 80 s so that the buffer fills (50 s) and then rolls over.
    let s = run(config, &fig6_wave(), 80.0, 14.0, 61);
    println!(
        "heave (least squares), {} updates: period error ≤ {:.3}%, amplitude ≤ {:.3}%, 4 s deck height ≤ {:.2}% of A, rate ≤ {:.2}%",
        s.updates,
        100.0 * s.worst_period,
        100.0 * s.worst_amplitude,
        100.0 * s.worst_height,
        100.0 * s.worst_rate
    );
    assert!(s.updates >= 60);
    assert!(s.worst_period < 0.02, "period error {}", s.worst_period);
    assert!(
        s.worst_amplitude < 0.05,
        "amplitude error {}",
        s.worst_amplitude
    );
    assert!(
        s.worst_height < 0.10,
        "height prediction error {}",
        s.worst_height
    );
    assert!(
        s.worst_rate < 0.10,
        "rate prediction error {}",
        s.worst_rate
    );
}

/// The paper's amplitude formula (signal power of the heights), same bounds.
#[test]
fn fig6_with_the_signal_power_amplitude() {
    let config = HeaveConfig {
        amplitude_method: AmplitudeMethod::SignalPower,
        ..HeaveConfig::default()
    };
    let s = run(config, &fig6_wave(), 80.0, 14.0, 62);
    println!(
        "heave (signal power), {} updates: period error ≤ {:.3}%, amplitude ≤ {:.3}%, 4 s deck height ≤ {:.2}% of A",
        s.updates,
        100.0 * s.worst_period,
        100.0 * s.worst_amplitude,
        100.0 * s.worst_height
    );
    assert!(s.worst_period < 0.02, "period error {}", s.worst_period);
    assert!(
        s.worst_amplitude < 0.05,
        "amplitude error {}",
        s.worst_amplitude
    );
    assert!(
        s.worst_height < 0.10,
        "height prediction error {}",
        s.worst_height
    );
}

/// The FFT peak alone (no least-squares refinement of the frequency) with interpolation between
/// bins, from a full buffer (M = 1000 samples, 50 s ≈ 7 periods; the bins are 0.02 Hz apart,
/// 14 % of the wave frequency): period within 2 %.
#[test]
fn fft_interpolation_alone_finds_the_period() {
    let config = HeaveConfig {
        refine_iterations: 0,
        ..HeaveConfig::default()
    };
    let s = run(config, &fig6_wave(), 80.0, 50.0, 63);
    println!(
        "heave (FFT interpolation only, full buffer): period error ≤ {:.3}%",
        100.0 * s.worst_period
    );
    assert!(s.worst_period < 0.02, "period error {}", s.worst_period);
}

/// Two sinusoids (10 s swell of 0.8 m, the paper's Fig. 10 wave, plus a 4 s wind sea of
/// 0.2 m) with K = 2 components: both periods within 2 %, amplitudes within 5 % (of their own
/// size), from a full buffer.
#[test]
fn two_components_are_separated() {
    let config = HeaveConfig {
        components: 2,
        ..HeaveConfig::default()
    };
    let wave = Wave {
        mean: 0.8,
        parts: vec![(0.8, 10.0, 0.3), (0.2, 4.0, -1.1)],
    };
    let mut est = HeaveEstimator::new(config).unwrap();
    let mut noise = Noise::new(64);
    for i in 0..1200 {
        let t = i as f64 * 0.05;
        est.push(HeaveSample {
            t,
            height: wave.height(t) + noise.gauss(0.05),
            vertical_accel: wave.accel(t) + noise.gauss(0.05),
        })
        .unwrap();
    }
    let e = *est.update().unwrap();
    let mut found: Vec<_> = e.components().to_vec();
    found.sort_by(|a, b| b.period().total_cmp(&a.period()));
    for (c, (a, p, _)) in found.iter().zip(&wave.parts) {
        println!(
            "component: period {:.4} s (true {p}), amplitude {:.4} m (true {a})",
            c.period(),
            c.amplitude
        );
        assert!((c.period() - p).abs() / p < 0.02);
        assert!((c.amplitude - a).abs() / a < 0.05);
    }
}

/// Before enough samples, `update` says so; a gap restarts the buffer.
#[test]
fn not_enough_data_and_gaps() {
    let mut est = HeaveEstimator::new(HeaveConfig::default()).unwrap();
    assert!(matches!(
        est.update(),
        Err(HeaveError::NotEnoughData { have: 0, .. })
    ));
    let mut out = [DeckPoint::default(); 4];
    assert!(est.predict(0.0, 0.1, &mut out).is_err());
    for i in 0..100 {
        let t = i as f64 * 0.05;
        est.push(HeaveSample {
            t,
            height: (t).sin(),
            vertical_accel: -(t).sin(),
        })
        .unwrap();
    }
    assert_eq!(est.len(), 100);
    est.push(HeaveSample {
        t: 100.0,
        height: 0.0,
        vertical_accel: 0.0,
    })
    .unwrap();
    assert_eq!((est.len(), est.restarts()), (1, 1));
}

/// Deck samples relayed over a link arrive late and out of order (here: 75 ± 20 ms latency at
/// 20 Hz, so about one sample in 25 overtakes another, and a buffer that wraps around). Each is
/// inserted where its timestamp belongs, so the estimator that got them reordered holds the
/// same buffer and gives bit for bit the same estimate and deck prediction as one that got them
/// in order; duplicates are rejected.
#[test]
fn reordered_samples_give_the_same_estimate_as_ordered_ones() {
    let config = HeaveConfig::default();
    let wave = fig6_wave();
    let mut noise = Noise::new(11);
    let h = config.sample_period;
    let samples: Vec<HeaveSample> = (0..1500)
        .map(|i| {
            let t = i as f64 * h;
            HeaveSample {
                t,
                height: wave.height(t) + noise.gauss(config.sigma_height),
                vertical_accel: wave.accel(t) + noise.gauss(config.sigma_accel),
            }
        })
        .collect();
    // arrival times with a log-normal-like latency, then sorted by arrival
    let mut arrivals: Vec<(f64, HeaveSample)> = samples
        .iter()
        .map(|s| {
            let latency = (0.075 + noise.gauss(0.02)).max(0.005);
            (s.t + latency, *s)
        })
        .collect();
    arrivals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let overtaken = arrivals.windows(2).filter(|w| w[1].1.t < w[0].1.t).count();
    assert!(overtaken > 30, "only {overtaken} samples out of order");

    let mut ordered = HeaveEstimator::new(config).unwrap();
    let mut reordered = HeaveEstimator::new(config).unwrap();
    let (mut a, mut b) = ([DeckPoint::default(); 41], [DeckPoint::default(); 41]);
    let (mut next, mut compared) = (0, 0);
    for (k, (arrival, s)) in arrivals.iter().enumerate() {
        reordered.push(*s).unwrap();
        // the in-order twin gets every sample up to the newest one the other has seen
        while next < samples.len() && samples[next].t <= s.t {
            ordered.push(samples[next]).unwrap();
            next += 1;
        }
        // compare whenever both hold the same samples (nothing in flight)
        let in_flight = arrivals[k + 1..].iter().any(|(_, x)| x.t < s.t);
        if k % 50 == 0 && !in_flight && ordered.len() >= 200 {
            let ea = *ordered.update().unwrap();
            let eb = *reordered.update().unwrap();
            assert_eq!(ea, eb, "at arrival {arrival}");
            ordered.predict(*arrival, 0.1, &mut a).unwrap();
            reordered.predict(*arrival, 0.1, &mut b).unwrap();
            assert_eq!(a, b);
            compared += 1;
        }
    }
    assert!(compared >= 10, "compared only {compared} times");
    assert_eq!(ordered.len(), config.capacity);
    assert_eq!((ordered.rejected(), reordered.rejected()), (0, 0));
    // a duplicate is refused and counted
    assert!(reordered.push(samples[1400]).is_err());
    assert_eq!(reordered.rejected(), 1);
}
