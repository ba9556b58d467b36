//! Units: the one definition of every conversion factor the project uses, and the table of
//! unit strings that mission, scenario, vehicle, model and log files may state.
//!
//! The paper works in feet, knots, pounds and degrees (Ozimina & Bierman, "Research Vehicle
//! Overview"); the code works in SI. Each constant is the SI value of one of the unit
//! (exact by definition: international foot and pound, 1959; nautical mile, 1929; standard
//! gravity, 3rd CGPM 1901).

/// One international foot in metres.
pub const FT: f64 = 0.3048;
/// One inch in metres.
pub const INCH: f64 = 0.0254;
/// One international nautical mile in metres.
pub const NMI: f64 = 1852.0;
/// One knot (nautical mile per hour) in metres per second.
pub const KN: f64 = NMI / 3600.0;
/// One pound (mass) in kilograms.
pub const LB: f64 = 0.453_592_37;
/// Standard gravity g_n (m/s^2).
pub const G: f64 = 9.80665;
/// One pound-force in newtons (`LB * G`).
pub const LBF: f64 = LB * G;
/// One degree in radians.
pub const DEG: f64 = core::f64::consts::PI / 180.0;

/// A unit a file may state: its name as written, what it measures, and its size in the SI
/// unit of that dimension (for angles the radian).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// The unit as written in files and messages (`"ft"`, `"deg/s"`, `"kn"`).
    pub name: &'static str,
    /// What it measures (`"length"`, `"angular rate"`); units convert only within one.
    pub dimension: &'static str,
    /// The unit in SI (`FT` for `"ft"`, `1.0` for `"m"`).
    pub si: f64,
}

const fn u(name: &'static str, dimension: &'static str, si: f64) -> Unit {
    Unit {
        name,
        dimension,
        si,
    }
}

/// Every unit string the project's files accept, with its dimension and SI factor.
pub const UNITS: &[Unit] = &[
    u("deg", "angle", DEG),
    u("rad", "angle", 1.0),
    u("deg/s", "angular rate", DEG),
    u("rad/s", "angular rate", 1.0),
    u("deg/s^2", "angular acceleration", DEG),
    u("rad/s^2", "angular acceleration", 1.0),
    u("ft", "length", FT),
    u("m", "length", 1.0),
    u("in", "length", INCH),
    u("nmi", "length", NMI),
    u("ft/s", "speed", FT),
    u("m/s", "speed", 1.0),
    u("kn", "speed", KN),
    u("ft/s^2", "acceleration", FT),
    u("m/s^2", "acceleration", 1.0),
    u("s", "time", 1.0),
    u("lb", "mass", LB),
    u("kg", "mass", 1.0),
    u("lbf", "force", LBF),
    u("N", "force", 1.0),
    u("rpm", "shaft speed", 1.0),
    u("1", "dimensionless", 1.0),
];

/// The unit named `name`, if the project knows it.
pub fn unit(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

/// Factor taking a value in unit `from` to unit `to` (`None` if either is unknown or they
/// measure different things). `factor("m", "ft")` is `1 / FT`.
pub fn factor(from: &str, to: &str) -> Option<f64> {
    let (a, b) = (unit(from)?, unit(to)?);
    (a.dimension == b.dimension).then(|| a.si / b.si)
}

/// The form a unit takes as a key or column suffix: `/` becomes `_` and `^` is dropped
/// (`"deg/s^2"` gives `"deg_s2"`). Writes into `out` and returns the used part.
pub fn key_suffix<'a>(name: &str, out: &'a mut [u8; 16]) -> &'a str {
    let mut n = 0;
    for b in name.bytes() {
        let c = match b {
            b'/' => b'_',
            b'^' => continue,
            c => c,
        };
        if n < out.len() {
            out[n] = c;
            n += 1;
        }
    }
    core::str::from_utf8(&out[..n]).unwrap_or("")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_factors_equal_their_definitions() {
        assert_eq!(LBF, 4.448_221_615_260_5);
        assert_eq!(KN, 0.514_444_444_444_444_5);
        assert_eq!(factor("m", "ft"), Some(1.0 / 0.3048));
        assert_eq!(factor("rad", "deg"), Some(57.295_779_513_082_32));
        assert_eq!(factor("kn", "m/s"), Some(KN));
        assert_eq!(factor("ft", "s"), None);
        assert_eq!(factor("furlong", "m"), None);
    }

    #[test]
    fn names_are_unique_and_suffixes_plain() {
        for (i, a) in UNITS.iter().enumerate() {
            assert!(
                UNITS[i + 1..].iter().all(|b| b.name != a.name),
                "{}",
                a.name
            );
        }
        let mut buf = [0; 16];
        assert_eq!(key_suffix("deg/s^2", &mut buf), "deg_s2");
        assert_eq!(key_suffix("ft", &mut buf), "ft");
    }
}
