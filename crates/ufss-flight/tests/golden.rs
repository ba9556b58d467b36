//! Golden replay (DESIGN.md, testing): a fixed input sequence through every filter, output
//! compared with the committed `tests/golden/filters.csv`. A change that alters the numbers on
//! purpose re-blesses the file in the same commit:
//! `UFSS_BLESS=1 cargo test --release -p ufss-flight --test golden` rewrites it and fails
//! (saying what changed); the next run without `UFSS_BLESS` passes on the new file.
//!
//! The sequence: a 5-state model with the seed paper's depth/pitch pattern, two noise inputs, a
//! Markov step on state 0 every step, three gated scalar measurements (one of them a wild point
//! every 17 steps), 300 steps; inputs from a fixed linear congruential generator, so no
//! dependency can change them. The conventional filter in f32 loses positive definiteness on
//! this sequence (its refusal is part of the record).

use std::fmt::Write as _;
use ufss_flight::ud::{CovarianceFilter, CovarianceForm, DenseFilter, UdFilter};
use ufss_flight::Real;

const N: usize = 5;
const STEPS: usize = 300;

/// Numerical Recipes' LCG mapped to [-1, 1): fixed forever.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn run<T: Real, F: CovarianceFilter<T, N>>(mut f: F, name: &str, out: &mut String) {
    let mut rng = Lcg(12345);
    let mut phi = [[T::zero(); N]; N];
    let base = [
        [0.80, -0.10, -0.05, 0.0, 0.0],
        [0.50, 0.97, -0.01, 0.0, 0.0],
        [0.10, 0.99, 1.0, 0.0, 0.0],
        [0.0, 0.0, -0.07, 0.6, 0.0],
        [0.0, 0.0, -0.03, 0.8, 1.0],
    ];
    for i in 0..N {
        for j in 0..N {
            phi[i][j] = T::lit(base[i][j]);
        }
    }
    let mut g = [[T::zero(); N]; 2];
    g[0][0] = T::one();
    g[1][3] = T::one();
    let q = [T::lit(1e-3), T::lit(4e-3)];
    let mut h = [[T::zero(); N]; 3];
    h[0][4] = T::one();
    h[1][2] = T::one();
    h[2][1] = T::one();
    let r = [T::lit(0.25), T::lit(0.01), T::lit(0.0025)];
    let mut rejected = 0;
    for k in 0..STEPS {
        f.predict(&phi, &g, &q).unwrap();
        f.markov(0, T::lit(0.9), T::lit(1e-4)).unwrap();
        for a in 0..3 {
            // Uniform noise of variance r, and a 40-sigma wild point on depth every 17 steps.
            let sd = r[a].wide().sqrt();
            let wild = if a == 0 && k % 17 == 16 {
                40.0 * sd
            } else {
                0.0
            };
            let z = T::lit(rng.next() * 3f64.sqrt() * sd + wild);
            match f.update(z, &h[a], r[a], Some(T::lit(4.0))) {
                Ok(u) if !u.accepted => rejected += 1,
                Ok(_) => {}
                Err(e) => {
                    // A covariance form losing positive definiteness is part of the record.
                    writeln!(out, "{name},{k},refused measurement {a}: {e:?}").unwrap();
                    return;
                }
            }
        }
        if k % 10 == 9 {
            let p = f.covariance_diagonal();
            write!(out, "{name},{k}").unwrap();
            for v in f.x() {
                write!(out, ",{:.17e}", v.wide()).unwrap();
            }
            for v in p {
                write!(out, ",{:.17e}", v.wide()).unwrap();
            }
            writeln!(out, ",{rejected}").unwrap();
        }
    }
}

fn produce() -> String {
    let mut s = String::from("filter,step,x0,x1,x2,x3,x4,p0,p1,p2,p3,p4,rejected\n");
    let x0 = [0.0; N];
    let p0 = [
        [1.0, 0.2, 0.0, 0.0, 0.0],
        [0.2, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 2.0, 0.5],
        [0.0, 0.0, 0.0, 0.5, 4.0],
    ];
    let p32 = p0.map(|r| r.map(|v| v as f32));
    run(UdFilter::<f64, N>::new(x0, &p0).unwrap(), "ud_f64", &mut s);
    run(
        UdFilter::<f32, N>::new([0.0; N], &p32).unwrap(),
        "ud_f32",
        &mut s,
    );
    for (form, name) in [
        (CovarianceForm::Conventional, "conventional"),
        (CovarianceForm::Joseph, "joseph"),
    ] {
        run(
            DenseFilter::<f64, N>::new(x0, &p0, form).unwrap(),
            &format!("{name}_f64"),
            &mut s,
        );
        run(
            DenseFilter::<f32, N>::new([0.0; N], &p32, form).unwrap(),
            &format!("{name}_f32"),
            &mut s,
        );
    }
    s
}

/// Compares `got` with the golden text `want`; the first difference, or `None`.
fn difference(got: &str, want: &str) -> Option<String> {
    let (gl, wl): (Vec<_>, Vec<_>) = (got.lines().collect(), want.lines().collect());
    if gl.len() != wl.len() {
        return Some(format!(
            "row count {} against golden {}",
            gl.len(),
            wl.len()
        ));
    }
    if gl.first() != wl.first() {
        return Some("header differs".into());
    }
    for (g, w) in gl.iter().zip(&wl).skip(1) {
        let (gf, wf): (Vec<_>, Vec<_>) = (g.split(',').collect(), w.split(',').collect());
        if gf.len() < 3 || gf.len() != wf.len() || gf[..2] != wf[..2] {
            return Some(format!("row {g:?} against golden {w:?}"));
        }
        if gf[2].starts_with("refused") || wf[2].starts_with("refused") {
            if g != w {
                return Some(format!("row {g:?} against golden {w:?}"));
            }
            continue;
        }
        if gf.last() != wf.last() {
            return Some(format!("{}: rejected count at step {}", gf[0], gf[1]));
        }
        let tol = if gf[0].ends_with("f32") { 1e-6 } else { 1e-12 };
        for (a, b) in gf[2..gf.len() - 1].iter().zip(&wf[2..wf.len() - 1]) {
            let (a, b): (f64, f64) = match (a.parse(), b.parse()) {
                (Ok(a), Ok(b)) => (a, b),
                _ => return Some(format!("unreadable number in {g:?} or {w:?}")),
            };
            if (a - b).abs().is_nan() || (a - b).abs() > tol * b.abs().max(1e-3) {
                return Some(format!(
                    "{} step {}: {a:e} against golden {b:e}",
                    gf[0], gf[1]
                ));
            }
        }
    }
    None
}

/// The replay against the committed file. With `UFSS_BLESS` set the comparison is made first
/// and the file rewritten only then; the test fails whenever the numbers changed, blessed or
/// not, so a run with `UFSS_BLESS` set never passes silently: commit the new file and run
/// again without it.
#[test]
fn filters_replay_the_golden_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/filters.csv");
    let got = produce();
    let want = std::fs::read_to_string(path).unwrap_or_default();
    let diff = if want.is_empty() {
        Some(format!("no golden file at {path}"))
    } else {
        difference(&got, &want)
    };
    let bless = std::env::var_os("UFSS_BLESS").is_some();
    if bless && (diff.is_some() || got != want) {
        std::fs::write(path, &got).unwrap();
        panic!(
            "UFSS_BLESS: {path} rewritten ({}); review and commit it, then run again without \
             UFSS_BLESS",
            diff.as_deref()
                .unwrap_or("last digits changed within tolerance")
        );
    }
    if let Some(d) = diff {
        panic!("{d} (if the change is intended, bless with UFSS_BLESS=1)");
    }
}

#[test]
fn the_comparison_catches_a_changed_number() {
    let got = produce();
    assert_eq!(difference(&got, &got), None);
    let mut lines: Vec<String> = got.lines().map(String::from).collect();
    let row = lines
        .iter()
        .position(|l| l.starts_with("ud_f64,"))
        .expect("a ud_f64 row");
    let mut fields: Vec<String> = lines[row].split(',').map(String::from).collect();
    let v: f64 = fields[2].parse().unwrap();
    fields[2] = format!("{:.17e}", v + 1e-6 * v.abs().max(1.0));
    lines[row] = fields.join(",");
    let changed = lines.join("\n") + "\n";
    assert!(difference(&got, &changed).is_some());
    assert!(difference(&got, &got[..got.len() / 2]).is_some());
}
