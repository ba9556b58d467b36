//! The Riccati solvers on the CAREX/DAREX benchmark cases with closed-form solutions (Abels &
//! Benner 1999, SLICOT Working Notes 1999-14 and -16; shared/reference/test-problems.md
//! section 2), the problems with no stabilizing solution, bad input, and candidates that a
//! residual-only check would accept. Run with `--nocapture` for the accuracy table.

use ufss_flight::riccati::{
    care, dare, dare_gain, dlqr, lqr, verify_care, verify_dare, Argument, Check, Options,
    RiccatiError,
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
            tol32: if e >= 1e-2 { Some(1e-4) } else { None },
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
            tol32: if e >= 1e-1 { Some(1e-4) } else { None },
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
            tol32: if r >= 1e6 { None } else { Some(1e-3) },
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

/// A rotation by `t` radians, to hide a decoupled problem's structure.
fn rot(t: f64) -> M2 {
    [[t.cos(), -t.sin()], [t.sin(), t.cos()]]
}

fn mm(a: &M2, b: &M2) -> M2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

fn tr(a: &M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

/// The other solutions of a DARE: for A = diag(2, 0.5), B = R = Q = I (rotated), each scalar
/// equation x = a^2 x - a^2 x^2 / (1 + x) + 1 has two roots; only the pair of positive roots is
/// stabilizing. Every other pair solves the equation to round-off, and a residual-only check
/// passes it; the verification must refuse it (indefinite X, unstable closed loop).
#[test]
fn residual_only_check_would_pass_the_other_solutions() {
    let t = rot(0.7);
    let a = mm(&mm(&t, &[[2.0, 0.0], [0.0, 0.5]]), &tr(&t));
    let b = t;
    let eye = [[1.0, 0.0], [0.0, 1.0]];
    let opts = Options::default();
    // x (1 + x) = a^2 x (1 + x) - a^2 x^2 + 1 + x, i.e. x^2 - a^2 x - 1 = 0.
    let roots = |a: f64| {
        let p = a * a;
        let d = (p * p + 4.0f64).sqrt();
        ((p + d) / 2.0, (p - d) / 2.0)
    };
    let (p1, n1) = roots(2.0);
    let (p2, n2) = roots(0.5);
    let good = dare(&a, &b, &eye, &eye, &opts).unwrap();
    let want = mm(&mm(&t, &[[p1, 0.0], [0.0, p2]]), &tr(&t));
    assert!(rel_err(&good.x, &want) < 1e-14);
    for (x1, x2) in [(n1, p2), (p1, n2), (n1, n2)] {
        let x = mm(&mm(&t, &[[x1, 0.0], [0.0, x2]]), &tr(&t));
        match verify_dare(
            &a,
            &b,
            &eye,
            &eye,
            &x,
            &Options {
                residual_tol: Some(1.0),
                ..opts
            },
        ) {
            Err(RiccatiError::VerificationFailed { which, value, .. }) => {
                assert!(
                    matches!(which, Check::PositiveSemidefinite | Check::ClosedLoop),
                    "{which:?} {value}"
                );
            }
            other => panic!("accepted a non-stabilizing solution: {other:?}"),
        }
        // ... although its residual is at round-off level:
        let strict = Options {
            residual_tol: Some(1e-14),
            stability_margin: Some(-1e9),
            allow_indefinite_q: true,
            ..opts
        };
        let res = verify_dare(&a, &b, &eye, &eye, &x, &strict);
        assert!(
            !matches!(
                res,
                Err(RiccatiError::VerificationFailed {
                    which: Check::Residual,
                    ..
                })
            ),
            "{res:?}"
        );
    }
    // The scalar A = 2, Q = 0: X = 0 solves it exactly and is >= 0, but leaves the loop at 2.
    let err = verify_dare(&[[2.0]], &[[1.0]], &[[0.0]], &[[1.0]], &[[0.0]], &opts).unwrap_err();
    assert!(
        matches!(err, RiccatiError::VerificationFailed { which: Check::ClosedLoop, value, .. } if value == 2.0)
    );
    let s = dare::<f64, 1, 1>(&[[2.0]], &[[1.0]], &[[0.0]], &[[1.0]], &opts).unwrap();
    assert!((s.x[0][0] - 3.0).abs() < 1e-14 && (s.closed_loop[0].0 - 0.5).abs() < 1e-14);
    // Continuous: A = 1, B = R = 1, Q = 0: X = 0 and X = 2 solve 2x - x^2 = 0; only 2 is stabilizing.
    let err = verify_care(&[[1.0]], &[[1.0]], &[[0.0]], &[[1.0]], &[[0.0]], &opts).unwrap_err();
    assert!(matches!(
        err,
        RiccatiError::VerificationFailed {
            which: Check::ClosedLoop,
            ..
        }
    ));
    let s = care::<f64, 1, 1>(&[[1.0]], &[[1.0]], &[[0.0]], &[[1.0]], &opts).unwrap();
    assert!((s.x[0][0] - 2.0).abs() < 1e-14);
}

#[test]
fn no_stabilizing_solution_is_an_error_with_the_reason() {
    let opts = Options::default();
    let eye = [[1.0, 0.0], [0.0, 1.0]];
    // Unstabilizable: the mode 2 is not reached by B.
    let a = [[2.0, 0.0], [0.0, 0.5]];
    let b = [[0.0], [1.0]];
    let e = dare(&a, &b, &eye, &[[1.0]], &opts).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NotStabilizable { eigenvalue } if (eigenvalue.0 - 2.0).abs() < 1e-9),
        "{e}"
    );
    let ac = [[1.0, 0.0], [0.0, -1.0]];
    let e = care(&ac, &b, &eye, &[[1.0]], &opts).unwrap_err();
    assert!(matches!(e, RiccatiError::NotStabilizable { .. }), "{e}");
    // Undetectable on the boundary: the mode 1 (discrete) / 0 (continuous) is unseen by Q.
    let a = [[1.0, 0.0], [0.0, 0.5]];
    let b = [[1.0], [1.0]];
    let q = [[0.0, 0.0], [0.0, 1.0]];
    let e = dare(&a, &b, &q, &[[1.0]], &opts).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NotDetectable { eigenvalue } if (eigenvalue.0 - 1.0).abs() < 1e-9),
        "{e}"
    );
    let a = [[0.0, 0.0], [0.0, -1.0]];
    let e = care(&a, &b, &q, &[[1.0]], &opts).unwrap_err();
    assert!(matches!(e, RiccatiError::NotDetectable { .. }), "{e}");
    // A rotation on the unit circle unseen by Q.
    let (c, s) = (0.6f64, 0.8f64);
    let e = dare(
        &[[c, -s], [s, c]],
        &[[1.0], [0.0]],
        &[[0.0, 0.0], [0.0, 0.0]],
        &[[1.0]],
        &opts,
    )
    .unwrap_err();
    assert!(
        matches!(e, RiccatiError::NotDetectable { eigenvalue } if (eigenvalue.1.abs() - 0.8).abs() < 1e-9),
        "{e}"
    );
    // Indefinite Q: the symplectic pencil can meet the unit circle with every mode observable.
    // Scalar a = -1, b = r = 1: x (1 + x) = x (1 + x) - x^2 + q (1 + x), i.e. x^2 - q x - q = 0;
    // q = -4 gives the double root x = -2, closed loop a / (1 + x) = 1: on the unit circle.
    let lax = Options {
        allow_indefinite_q: true,
        ..opts
    };
    let e = dare(&[[-1.0]], &[[1.0]], &[[-4.0]], &[[1.0]], &lax).unwrap_err();
    assert!(
        matches!(e, RiccatiError::UnitCircleEigenvalue { spectral_radius } if (spectral_radius - 1.0).abs() < 1e-3),
        "{e}"
    );
    // Continuous: a = 1, b = r = 1, q = -1: x^2 - 2x + 1 = 0, the double root x = 1, closed
    // loop a - x = 0, on the imaginary axis.
    let e = care(&[[1.0]], &[[1.0]], &[[-1.0]], &[[1.0]], &lax).unwrap_err();
    assert!(
        matches!(e, RiccatiError::ImaginaryAxisEigenvalue { .. }),
        "{e}"
    );
}

#[test]
fn bad_input_names_the_argument() {
    let opts = Options::default();
    let eye = [[1.0, 0.0], [0.0, 1.0]];
    let a = [[0.9, 0.1], [0.0, 0.8]];
    let b = [[0.0], [1.0]];
    let mut an = a;
    an[1][0] = f64::NAN;
    assert_eq!(
        dare(&an, &b, &eye, &[[1.0]], &opts).unwrap_err(),
        RiccatiError::NonFinite {
            argument: Argument::A
        }
    );
    assert_eq!(
        care(&a, &[[f64::INFINITY], [0.0]], &eye, &[[1.0]], &opts).unwrap_err(),
        RiccatiError::NonFinite {
            argument: Argument::B
        }
    );
    assert_eq!(
        dare(&a, &b, &eye, &[[0.0]], &opts).unwrap_err(),
        RiccatiError::RNotPositiveDefinite
    );
    assert_eq!(
        lqr(&a, &b, &eye, &[[-1.0]], &opts).unwrap_err(),
        RiccatiError::RNotPositiveDefinite
    );
    let qi = [[1.0, 0.0], [0.0, -1.0]];
    assert!(
        matches!(dlqr(&a, &b, &qi, &[[1.0]], &opts).unwrap_err(), RiccatiError::QNotPositiveSemidefinite { min_eigenvalue } if min_eigenvalue == -1.0)
    );
    // dlqr insists on Q >= 0 even when the options allow an indefinite one.
    let lax = Options {
        allow_indefinite_q: true,
        ..opts
    };
    assert!(matches!(
        dlqr(&a, &b, &qi, &[[1.0]], &lax).unwrap_err(),
        RiccatiError::QNotPositiveSemidefinite { .. }
    ));
    assert!(matches!(
        dare(&a, &b, &[[1.0, 1.0], [0.0, 1.0]], &[[1.0]], &opts).unwrap_err(),
        RiccatiError::NotSymmetric {
            argument: Argument::Q,
            ..
        }
    ));
    let mut x = eye;
    x[0][0] = f64::NAN;
    assert_eq!(
        verify_dare(&a, &b, &eye, &[[1.0]], &x, &opts).unwrap_err(),
        RiccatiError::NonFinite {
            argument: Argument::X
        }
    );
    // Every error formats to one line naming its argument.
    for e in [
        RiccatiError::NonFinite {
            argument: Argument::R,
        },
        RiccatiError::RNotPositiveDefinite,
    ] {
        let s = format!("{e}");
        assert!(s.contains('R') && !s.contains('\n'), "{s}");
    }
}

/// The paper's depth/pitch model (models/ufss_depth.toml, eq. (1)) sampled at 1 s: the DARE
/// for Q = I, R = 1 in both words, the LQ gains and both against the refined f64 answer.
#[test]
fn depth_model_dlqr() {
    let (phi, gam) = depth_model_1s();
    let q = ufss_flight::linalg::identity::<f64, 5>();
    let opts = Options::default();
    let s = dlqr(&phi, &gam, &q, &[[1.0]], &opts).unwrap();
    let r = dlqr(
        &phi,
        &gam,
        &q,
        &[[1.0]],
        &Options {
            refine_steps: 2,
            ..opts
        },
    )
    .unwrap();
    let e = rel_err(&s.x, &r.x);
    let v = s.verification;
    println!(
        "depth model: its {} residual {:.2e} rho {:.4} X min eig {:.3e} vs refined {e:.2e}",
        v.iterations, v.relative_residual, v.closed_loop, v.min_eigenvalue
    );
    assert!(e < 1e-12 && v.closed_loop < 1.0 && v.min_eigenvalue > 0.0);
    let s32 = dlqr(
        &cast::<f32, 5, 5>(&phi),
        &cast::<f32, 5, 1>(&gam),
        &cast::<f32, 5, 5>(&q),
        &[[1.0f32]],
        &opts,
    )
    .unwrap();
    let e32 = rel_err(&s32.x, &r.x);
    println!(
        "depth model f32: its {} residual {:.2e} error {e32:.2e}",
        s32.verification.iterations, s32.verification.relative_residual
    );
    assert!(e32 < 1e-3);
}

/// Phi = exp(A h), Gamma = Psi B of the depth model for h = 1 s.
pub fn depth_model_1s() -> ([[f64; 5]; 5], [[f64; 1]; 5]) {
    let a = [
        [-11.564649, -8.043377, -0.319678, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-0.058782, -0.129303, -0.023765, -0.154180, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
    ];
    let b = [2.534855, 0.0, 0.0, 0.0, 0.0];
    let (phi, psi) = ufss_flight::linalg::phi_psi(&a, 1.0).unwrap();
    let g = ufss_flight::linalg::mat_vec(&psi, &b);
    (phi, g.map(|v| [v]))
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]
    /// Random 4-state 2-input problems (A scaled to spectral radius up to 1.5, Q = C'C + I/10):
    /// both solvers verify, and the unrefined answer agrees with the Newton-refined one.
    #[test]
    fn random_problems(v in proptest::collection::vec(-1.0f64..1.0, 40), scale in 0.1f64..1.5) {
        let mut a = [[0.0; 4]; 4];
        let mut b = [[0.0; 2]; 4];
        let mut q = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 { a[i][j] = scale * v[4 * i + j]; }
            for j in 0..2 { b[i][j] = v[16 + 2 * i + j]; }
        }
        for i in 0..4 { for j in 0..4 {
            q[i][j] = (0..4).map(|k| v[24 + 4 * k + i] * v[24 + 4 * k + j]).sum::<f64>() + if i == j { 0.1 } else { 0.0 };
        } }
        let r = [[1.0, 0.2], [0.2, 0.5]];
        let opts = Options::default();
        let refined = Options { refine_steps: 2, ..opts };
        for continuous in [false, true] {
            let (s, t) = if continuous {
                (care(&a, &b, &q, &r, &opts), care(&a, &b, &q, &r, &refined))
            } else {
                (dare(&a, &b, &q, &r, &opts), dare(&a, &b, &q, &r, &refined))
            };
            let (s, t) = (s.unwrap(), t.unwrap());
            proptest::prop_assert!(rel_err(&s.x, &t.x) < 1e-9, "{} {}", continuous, rel_err(&s.x, &t.x));
        }
    }
}

/// `dare_gain` runs the same checks as `dare` (cheap sufficient tests first, the eigenvalues
/// when those are inconclusive): on every discrete benchmark case, on the crafted and the
/// unsolvable problems, and on loops chosen to make each cheap test inconclusive, it returns
/// what `dare` returns or refuses as `dare` does.
#[test]
fn dare_gain_agrees_with_dare() {
    fn same<const N: usize, const M: usize>(
        a: &[[f64; N]; N],
        b: &[[f64; M]; N],
        q: &[[f64; N]; N],
        r: &[[f64; M]; M],
        opts: &Options,
    ) -> bool {
        match (dare(a, b, q, r, opts), dare_gain(a, b, q, r, opts)) {
            (Ok(s), Ok(g)) => s.x == g.x && s.k == g.k,
            (Err(e), Err(f)) => e == f,
            _ => false,
        }
    }
    let lax = Options {
        allow_indefinite_q: true,
        ..Options::default()
    };
    let opts = Options::default();
    let mut n = 0;
    for c in cases().iter().filter(|c| !c.continuous) {
        assert!(same(&c.a, &c.b, &c.q, &[[c.r]], &lax), "{}", c.name);
        n += 1;
    }
    assert!(n >= 10, "{n} discrete cases");
    // Q = 0 with an unstable A (the doubling meets X = 0: the fallback path), the crafted
    // rotation, and problems without a stabilizing solution.
    assert!(same(&[[2.0]], &[[1.0]], &[[0.0]], &[[1.0]], &opts));
    let t = rot(0.7);
    let a = mm(&mm(&t, &[[2.0, 0.0], [0.0, 0.5]]), &tr(&t));
    let eye = [[1.0, 0.0], [0.0, 1.0]];
    assert!(same(&a, &t, &eye, &eye, &opts));
    assert!(same(
        &[[2.0, 0.0], [0.0, 0.5]],
        &[[0.0], [1.0]],
        &eye,
        &[[1.0]],
        &opts
    ));
    assert!(same(
        &[[1.0, 0.0], [0.0, 0.5]],
        &[[1.0], [1.0]],
        &[[0.0, 0.0], [0.0, 1.0]],
        &[[1.0]],
        &opts
    ));
    // A stable, strongly non-normal loop near the unit circle: its powers still grow at A^256
    // (the power test is inconclusive, the eigenvalues decide). A = 0.999 I + 1e3 N, B small.
    let a = [[0.999, 1e3], [0.0, 0.999]];
    let b = [[1e-6], [1e-6]];
    assert!(same(&a, &b, &eye, &[[1.0]], &opts));
    // A singular X (Q of rank one on a decoupled stable A: X >= 0 with a zero eigenvalue, the
    // shifted Cholesky test then decides; and a case it cannot decide at all, X = 0).
    assert!(same(
        &[[0.5, 0.0], [0.0, 0.3]],
        &[[1.0], [0.0]],
        &[[1.0, 0.0], [0.0, 0.0]],
        &[[1.0]],
        &opts
    ));
    assert!(same(
        &[[0.5, 0.0], [0.0, 0.3]],
        &[[1.0], [0.0]],
        &[[0.0, 0.0], [0.0, 0.0]],
        &[[1.0]],
        &opts
    ));
}
