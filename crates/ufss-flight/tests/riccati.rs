//! The Riccati solvers on the CAREX/DAREX benchmark cases with closed-form solutions (Abels &
//! Benner 1999, SLICOT Working Notes 1999-14 and -16; shared/reference/test-problems.md
//! section 2), the problems with no stabilizing solution, bad input, and candidates that a
//! residual-only check would accept. Run with `--nocapture` for the accuracy table.

use ufss_flight::riccati::{
    care, dare, dlqr, lqr, verify_care, verify_dare, Argument, Check, Options, RiccatiError,
};
use ufss_flight::Real;

type M2 = [[f64; 2]; 2];

fn rel_err<T: Real, const N: usize>(x: &[[T; N]; N], want: &[[f64; N]; N]) -> f64 {
    let scale = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter()
        .flatten()
        .zip(want.iter().flatten())
        .fold(0.0f64, |m, (a, b)| m.max((a.wide() - b).abs()))
        / scale
}

fn cast<T: Real, const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[T; C]; R] {
    m.map(|r| r.map(T::lit))
}

const ES: [f64; 6] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

struct Case {
    name: String,
    continuous: bool,
    a: M2,
    b: [[f64; 1]; 2],
    q: M2,
    r: f64,
    x: M2,
    /// Tolerance on the largest entry error relative to the largest entry of X, in f64.
    tol64: f64,
    /// The same after two Newton refinement steps.
    tol_refined: f64,
    /// The same in f32; `None` where f32 may refuse (the problem is not solvable to f32
    /// precision: then the refusal is printed).
    tol32: Option<f64>,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    let s2 = 2f64.sqrt();
    v.push(Case {
        name: "CAREX 1.1".into(),
        continuous: true,
        a: [[0.0, 1.0], [0.0, 0.0]],
        b: [[0.0], [1.0]],
        q: [[1.0, 0.0], [0.0, 2.0]],
        r: 1.0,
        x: [[2.0, 1.0], [1.0, 2.0]],
        tol64: 1e-14,
        tol_refined: 1e-14,
        tol32: Some(1e-5),
    });
    let q12 = [[9.0, 6.0], [6.0, 4.0]];
    v.push(Case {
        name: "CAREX 1.2".into(),
        continuous: true,
        a: [[4.0, 3.0], [-4.5, -3.5]],
        b: [[1.0], [-1.0]],
        q: q12,
        r: 1.0,
        x: q12.map(|r| r.map(|v| (1.0 + s2) * v)),
        tol64: 1e-13,
        tol_refined: 1e-14,
        tol32: Some(1e-5),
    });
    for e in ES {
        let t = (1.0 + e * e).sqrt();
        let x12 = 1.0 / (2.0 + t);
        v.push(Case {
            name: format!("CAREX 2.1 e={e:.0e}"),
            continuous: true,
            a: [[1.0, 0.0], [0.0, -2.0]],
            b: [[e], [0.0]],
            q: [[1.0, 1.0], [1.0, 1.0]],
            r: 1.0,
            x: [
                [(1.0 + t) / (e * e), x12],
                [x12, (1.0 - e * e * x12 * x12) / 4.0],
            ],
            tol64: 1e-12,
            tol_refined: 1e-14,
            tol32: Some(1e-4),
        });
        let se = (1.0 + 2.0 * e).sqrt();
        v.push(Case {
            name: format!("CAREX 2.3 e={e:.0e}"),
            // X11 ~ 1/e: the error grows like eps / e; refinement recovers full accuracy.
            continuous: true,
            a: [[0.0, e], [0.0, 0.0]],
            b: [[0.0], [1.0]],
            q: [[1.0, 0.0], [0.0, 1.0]],
            r: 1.0,
            x: [[se / e, 1.0], [1.0, se]],
            tol64: 5e-16 / e,
            tol_refined: 1e-15,
            tol32: if e >= 1e-3 { Some(1e-4) } else { None },
        });
        v.push(Case {
            name: format!("CAREX 2.5 e={e:.0e}"),
            continuous: true,
            a: [[3.0 - e, 1.0], [4.0, 2.0 - e]],
            b: [[1.0], [1.0]],
            q: [
                [4.0 * e - 11.0, 2.0 * e - 5.0],
                [2.0 * e - 5.0, 2.0 * e - 2.0],
            ],
            r: 1.0,
            x: [[2.0, 1.0], [1.0, 1.0]],
            // The Hamiltonian's eigenvalues approach the imaginary axis as e -> 0: the
            // condition number grows like 1/e (Abels & Benner 1999, Example 2.5).
            tol64: 1e-14 / e,
            tol_refined: 1e-14 / e,
            tol32: Some(1e-2),
        });
        v.push(Case {
            name: format!("DAREX 2.3 e={e:.0e}"),
            continuous: false,
            a: [[0.0, e], [0.0, 0.0]],
            b: [[0.0], [1.0]],
            q: [[1.0, 0.0], [0.0, 1.0]],
            r: 1.0,
            x: [[1.0, 0.0], [0.0, 1.0 + e * e]],
            tol64: 1e-15,
            tol_refined: 1e-14,
            tol32: Some(1e-7),
        });
    }
    v.push(Case {
        name: "DAREX 1.3".into(),
        continuous: false,
        a: [[0.0, 1.0], [0.0, 0.0]],
        b: [[0.0], [1.0]],
        q: [[1.0, 2.0], [2.0, 4.0]],
        r: 1.0,
        x: [[1.0, 2.0], [2.0, 2.0 + 5f64.sqrt()]],
        tol64: 1e-15,
        tol_refined: 1e-14,
        tol32: Some(1e-6),
    });
    for r in [1e-2, 1.0, 1e2, 1e4, 1e6] {
        let c = (1.0 + (1.0f64 + 4.0 * r).sqrt()) / 2.0;
        v.push(Case {
            name: format!("DAREX 2.1 r={r:.0e}"),
            continuous: false,
            a: [[4.0, 3.0], [-4.5, -3.5]],
            b: [[1.0], [-1.0]],
            q: q12,
            r,
            x: q12.map(|row| row.map(|v| c * v)),
            // Conditioning grows with r (Abels & Benner 1999, Example 2.1).
            tol64: 1e-12,
            tol_refined: 1e-11,
            tol32: Some(if r >= 1e6 { 5e-3 } else { 1e-3 }),
        });
    }
    v
}

fn solve_case<T: Real>(c: &Case, opts: &Options) -> Result<(f64, f64, u32), RiccatiError> {
    let (a, b, q, r) = (
        cast::<T, 2, 2>(&c.a),
        cast::<T, 2, 1>(&c.b),
        cast::<T, 2, 2>(&c.q),
        [[T::lit(c.r)]],
    );
    let s = if c.continuous {
        care(&a, &b, &q, &r, opts)?
    } else {
        dare(&a, &b, &q, &r, opts)?
    };
    Ok((
        rel_err(&s.x, &c.x),
        s.verification.relative_residual,
        s.verification.iterations,
    ))
}

#[test]
fn benchmark_collection_closed_forms() {
    let opts = Options {
        allow_indefinite_q: true,
        ..Options::default()
    };
    let refined = Options {
        refine_steps: 2,
        ..opts
    };
    println!(
        "{:<22} {:>10} {:>10} {:>4} {:>10} {:>10}",
        "case", "f64 err", "refined", "its", "residual", "f32 err"
    );
    let mut bad = Vec::new();
    for c in cases() {
        let (e64, res, its) =
            solve_case::<f64>(&c, &opts).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        let (e_ref, _, _) =
            solve_case::<f64>(&c, &refined).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        let e32 = solve_case::<f32>(&c, &opts);
        let e32s = match &e32 {
            Ok((e, _, _)) => format!("{e:10.2e}"),
            Err(err) => format!("refused: {err}"),
        };
        println!(
            "{:<22} {e64:10.2e} {e_ref:10.2e} {its:4} {res:10.2e} {e32s}",
            c.name
        );
        if e64 > c.tol64 {
            bad.push(format!("{}: f64 error {e64:.2e} > {:.0e}", c.name, c.tol64));
        }
        if e_ref > c.tol_refined {
            bad.push(format!(
                "{}: refined error {e_ref:.2e} > {:.0e}",
                c.name, c.tol_refined
            ));
        }
        match (e32, c.tol32) {
            (Ok((e, _, _)), Some(tol)) if e > tol => {
                bad.push(format!("{}: f32 error {e:.2e} > {tol:.0e}", c.name))
            }
            (Err(err), Some(_)) => bad.push(format!("{}: f32 refused: {err}", c.name)),
            _ => {}
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
