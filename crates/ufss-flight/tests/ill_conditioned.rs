//! The ill-conditioned measurement update of `shared/reference/test-problems.md` §1 (Dyer &
//! McReynolds; Grewal & Andrews, "Kalman Filtering: Theory and Practice"): P0 = I, x0 =
//! (1, 1, -1), H = [[1, 1, 1], [1, 1, 1 + d]], R = d^2 I, processed as two sequential scalars.
//!
//! d runs over powers of two so that 1 + d and d^2 are exact in the word under test and the
//! closed-form answer applies to the problem the filter actually sees.

use ufss_flight::ud::{
    CovarianceFilter, CovarianceForm, DenseFilter, FilterError, UdFactors, UdFilter,
};
use ufss_flight::Real;

/// (x0, P0, the two rows of H, r).
type Problem<T> = ([T; 3], [[T; 3]; 3], [[T; 3]; 2], T);

fn problem<T: Real>(d: f64) -> Problem<T> {
    let eye = [
        [T::one(), T::zero(), T::zero()],
        [T::zero(), T::one(), T::zero()],
        [T::zero(), T::zero(), T::one()],
    ];
    let x = [T::one(), T::one(), -T::one()];
    let h = [[T::one(); 3], [T::one(), T::one(), T::one() + T::lit(d)]];
    (x, eye, h, T::lit(d) * T::lit(d))
}

/// Exact posterior covariance (test-problems.md §1).
fn exact_p(d: f64) -> [[f64; 3]; 3] {
    let a = 5.0 + 2.0 * d * (1.0 + d);
    let den = 8.0 + 2.0 * d * (1.0 + d);
    let c = -2.0 - d;
    [[a, -3.0, c], [-3.0, a, c], [c, c, 4.0 + d * d]].map(|r| r.map(|v| v / den))
}

/// Exact variance along the thin direction v = (1, 1, 1) / sqrt(3).
fn exact_thin(d: f64) -> f64 {
    5.0 * d * d / (3.0 * (8.0 + 2.0 * d + 2.0 * d * d))
}

fn thin_dir<T: Real>() -> [T; 3] {
    [T::lit(1.0 / 3f64.sqrt()); 3]
}

fn ud_posterior<T: Real>(d: f64) -> UdFilter<T, 3> {
    let (x, p, h, r) = problem::<T>(d);
    let mut f = UdFilter::new(x, &p).unwrap();
    for row in &h {
        assert!(f.update(T::zero(), row, r, None).unwrap().accepted);
    }
    f
}

#[test]
fn ud_f64_matches_closed_form_for_moderate_d() {
    for k in 1..=12 {
        let d = 2f64.powi(-k);
        let p = ud_posterior::<f64>(d).covariance();
        let want = exact_p(d);
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (p[i][j] - want[i][j]).abs() < 1e-9,
                    "d = 2^-{k}: P[{i}][{j}]"
                );
            }
        }
    }
}

#[test]
fn ud_f64_keeps_d_positive_and_thin_variance_accurate_to_d_1e_12() {
    // 2^-40 = 9.1e-13.
    for k in 1..=40 {
        let d = 2f64.powi(-k);
        let f = ud_posterior::<f64>(d);
        assert!(
            f.d().iter().all(|&v| v > 0.0),
            "d = 2^-{k}: D = {:?}",
            f.d()
        );
        let rel = (f.variance_along(&thin_dir()) - exact_thin(d)).abs() / exact_thin(d);
        assert!(
            rel < 1e-3,
            "d = 2^-{k}: thin-direction relative error {rel:e}"
        );
    }
}

#[test]
fn ud_f32_keeps_d_positive_and_thin_variance_accurate_to_d_1e_5() {
    // 2^-17 = 7.6e-6.
    for k in 1..=17 {
        let d = 2f64.powi(-k);
        let f = ud_posterior::<f32>(d);
        assert!(
            f.d().iter().all(|&v| v > 0.0),
            "d = 2^-{k}: D = {:?}",
            f.d()
        );
        let rel = (f.variance_along(&thin_dir()) as f64 - exact_thin(d)).abs() / exact_thin(d);
        assert!(
            rel < 5e-3,
            "d = 2^-{k}: thin-direction relative error {rel:e}"
        );
    }
}

#[test]
fn conventional_f32_failure_below_sqrt_eps_is_reported_not_crashed() {
    // d = 2^-13 = 1.2e-4 < sqrt(eps_f32) = 3.4e-4: the second update's S = h P h' + r is not
    // positive in f32. The filter must say so and keep its state.
    let d = 2f64.powi(-13);
    let (x, p, h, r) = problem::<f32>(d);
    let mut f = DenseFilter::new(x, &p, CovarianceForm::Conventional).unwrap();
    f.update(0.0, &h[0], r, None).unwrap();
    let before = f;
    assert_eq!(
        f.update(0.0, &h[1], r, None),
        Err(FilterError::InnovationVariance)
    );
    assert_eq!(f, before);
}

#[test]
fn conventional_and_joseph_f64_lose_positive_definiteness_below_sqrt_eps() {
    // d = 2^-30 = 9.3e-10 < sqrt(eps_f64) = 1.5e-8: both covariance forms come out of the update
    // with a matrix that is no longer positive definite (a U-D factorization of it fails),
    // while U-D keeps every D > 0 on the same problem (test above).
    let d = 2f64.powi(-30);
    let (x, p, h, r) = problem::<f64>(d);
    for form in [CovarianceForm::Conventional, CovarianceForm::Joseph] {
        let mut f = DenseFilter::new(x, &p, form).unwrap();
        for row in &h {
            f.update(0.0, row, r, None).unwrap();
        }
        assert!(
            UdFactors::<f64, 3>::factorize(&f.covariance()).is_err(),
            "{form:?}: P = {:?}",
            f.covariance()
        );
    }
}
