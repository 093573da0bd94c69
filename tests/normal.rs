//! The bulk normal generator of the fast kernel: moments, tails and a
//! Kolmogorov–Smirnov test against the exact normal CDF, on every code path
//! this CPU runs (instruction set and table lookup), and the same bits on
//! all of them. Seeds are fixed, so nothing here can flake; the stated
//! levels say how unlikely a failure of a correct generator would have
//! been.

use gyrolat::random::isa::Isa;
use gyrolat::random::normal::{fill, fill_baseline, fill_on};

fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// `n` normals drawn on `isa`, 8192 per key from key 1 on.
fn sample(isa: Isa, n: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(n);
    let mut buf = vec![0.0; 8192];
    let mut key = 1u64;
    while v.len() < n {
        fill_on(isa, key, &mut buf);
        v.extend_from_slice(&buf);
        key += 1;
    }
    v.truncate(n);
    v
}

/// Mean, variance, skewness and kurtosis of 4·10⁶ draws, each within 5
/// standard errors of N(0, 1): se(mean) = 1/√n, se(var) = √(2/n),
/// se(skew) ≈ √(6/n), se(excess kurtosis) ≈ √(24/n). A correct generator
/// fails one of the four with probability ≈ 2.3e-6. On every path (the same
/// numbers, so the same verdict: a path that drew others would show here
/// as well as in `every_path_draws_the_same_numbers`).
#[test]
fn moments() {
    for &isa in Isa::available() {
        moments_on(isa);
    }
}

fn moments_on(isa: Isa) {
    let n = 4_000_000;
    let v = sample(isa, n);
    let nf = n as f64;
    let mean = v.iter().sum::<f64>() / nf;
    let m2 = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / nf;
    let m3 = v.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / nf;
    let m4 = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / nf;
    assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
    assert!((m2 - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "var {m2}");
    assert!((m3 / m2.powf(1.5)).abs() < 5.0 * (6.0 / nf).sqrt(), "skew");
    assert!(
        (m4 / (m2 * m2) - 3.0).abs() < 5.0 * (24.0 / nf).sqrt(),
        "kurtosis {}",
        m4 / (m2 * m2)
    );
}

/// Tail counts beyond 2, 3, 3.5, 4 (inside the base layer, R = 4.386) and 4.5
/// (the tail algorithm) against the exact probabilities: each count is
/// Binomial(n, p); within 5 sd (p ≈ 6e-7 each of failing by chance). On
/// every path.
#[test]
fn tails() {
    for &isa in Isa::available() {
        tails_on(isa);
    }
}

fn tails_on(isa: Isa) {
    let n = 4_000_000;
    let v = sample(isa, n);
    for t in [2.0, 3.0, 3.5, 4.0, 4.5] {
        let p = 2.0 * (1.0 - phi(t));
        let k = v.iter().filter(|x| x.abs() > t).count() as f64;
        let sd = (n as f64 * p * (1.0 - p)).sqrt();
        assert!(
            (k - n as f64 * p).abs() < 5.0 * sd,
            "|z| > {t}: {k} vs {}",
            n as f64 * p
        );
    }
    let pos = v.iter().filter(|&&x| x > 4.386).count() as f64;
    let neg = v.iter().filter(|&&x| x < -4.386).count() as f64;
    assert!(
        (pos - neg).abs() < 5.0 * (pos + neg).sqrt(),
        "tail symmetry {pos} {neg}"
    );
}

/// Kolmogorov–Smirnov distance of 10⁶ draws from Φ. At n = 10⁶ the 99.9 %
/// critical value is 1.949/√n = 1.95e-3: a correct generator exceeds it with
/// probability 0.001. On every path.
#[test]
fn kolmogorov_smirnov() {
    for &isa in Isa::available() {
        kolmogorov_smirnov_on(isa);
    }
}

fn kolmogorov_smirnov_on(isa: Isa) {
    let n = 1_000_000;
    let mut v = sample(isa, n);
    v.sort_by(f64::total_cmp);
    let nf = n as f64;
    let d = v
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let c = phi(x);
            (c - i as f64 / nf)
                .abs()
                .max(((i + 1) as f64 / nf - c).abs())
        })
        .fold(0.0, f64::max);
    assert!(d < 1.949 / nf.sqrt(), "KS distance {d}");
}

#[test]
fn same_key_same_numbers() {
    let (mut a, mut b, mut c) = (vec![0.0; 1000], vec![0.0; 1000], vec![0.0; 1000]);
    fill(5, &mut a);
    fill(5, &mut b);
    fill(6, &mut c);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().all(|x| x.is_finite()));
}

/// Every path this CPU runs (instruction set and table lookup, both
/// lookups on AVX-512) draws the baseline's numbers, bit for bit: 2.1·10⁶
/// normals over 256 keys (about 2 500 of them through the slow path), and
/// lengths that end inside a vector and inside a block.
#[test]
fn every_path_draws_the_same_numbers() {
    let paths = Isa::available();
    assert!(paths.contains(&gyrolat::random::normal::detect()));
    for len in [8192, 8191, 300, 7, 1] {
        let keys = if len == 8192 { 1..257 } else { 11..14 };
        for key in keys {
            let mut want = vec![0.0; len];
            fill_baseline(key, &mut want);
            for &isa in paths {
                let mut got = vec![0.0; len];
                fill_on(isa, key, &mut got);
                let same = got
                    .iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{} key {key} len {len}", isa.name());
            }
        }
    }
}

/// Golden value: FNV-1a over the bits of `fill(1, 8192)`. A change here
/// changes every published number and must be deliberate.
#[test]
fn golden_stream() {
    let mut v = vec![0.0; 8192];
    fill(1, &mut v);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in &v {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    assert_eq!(h, 0x4d1b_25d4_23b9_3a7e, "{h:#x}");
}

/// A stream drawn piece by piece (pieces multiples of 8, across block
/// boundaries) gives the numbers of one fill, on every path.
#[test]
fn pieces_of_a_stream_are_one_fill() {
    let mut whole = vec![0.0; 8192];
    fill(3, &mut whole);
    for &isa in Isa::available() {
        let mut s = gyrolat::random::normal::Stream::on(isa, 3);
        let mut got = Vec::new();
        for len in [8, 256, 264, 6000, 8192 - 8 - 256 - 264 - 6000] {
            let mut piece = vec![0.0; len];
            s.fill(&mut piece);
            got.extend_from_slice(&piece);
        }
        assert_eq!(got, whole, "{}", isa.name());
    }
}
