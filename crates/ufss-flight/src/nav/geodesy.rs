//! WGS-84 radii of curvature and small local-tangent-plane offsets (no_std, f64).

use num_traits::Float;

/// WGS-84 semi-major axis a (m) (NIMA TR8350.2, Table 3.1).
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening f = 1 / 298.257223563.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared e^2 = f (2 - f).
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// Meridian radius of curvature R_N (Groves 2013, eq. (2.105)):
/// `R_N = a (1 - e^2) / (1 - e^2 sin^2 L)^(3/2)`.
pub fn meridian_radius(lat: f64) -> f64 {
    let s = Float::sin(lat);
    let w = 1.0 - WGS84_E2 * s * s;
    WGS84_A * (1.0 - WGS84_E2) / (w * Float::sqrt(w))
}

/// Transverse (prime-vertical) radius of curvature R_E (Groves 2013, eq. (2.106)):
/// `R_E = a / sqrt(1 - e^2 sin^2 L)`.
pub fn transverse_radius(lat: f64) -> f64 {
    let s = Float::sin(lat);
    WGS84_A / Float::sqrt(1.0 - WGS84_E2 * s * s)
}

/// A geodetic position (rad), WGS-84.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LatLon {
    /// Geodetic latitude (rad).
    pub lat: f64,
    /// Longitude (rad), east positive.
    pub lon: f64,
}

impl LatLon {
    /// From degrees.
    pub fn from_deg(lat_deg: f64, lon_deg: f64) -> Self {
        Self {
            lat: lat_deg.to_radians(),
            lon: lon_deg.to_radians(),
        }
    }
    /// Latitude in degrees.
    pub fn lat_deg(&self) -> f64 {
        self.lat.to_degrees()
    }
    /// Longitude in degrees.
    pub fn lon_deg(&self) -> f64 {
        self.lon.to_degrees()
    }
    /// True when both are finite and latitude is within +-90 deg.
    pub fn is_valid(&self) -> bool {
        self.lat.is_finite()
            && self.lon.is_finite()
            && self.lat.abs() <= core::f64::consts::FRAC_PI_2
    }
}

/// Wraps a longitude difference to (-pi, pi].
pub fn wrap_lon(d: f64) -> f64 {
    let two_pi = core::f64::consts::TAU;
    let mut w = d - two_pi * Float::floor((d + core::f64::consts::PI) / two_pi);
    if w <= -core::f64::consts::PI {
        w += two_pi;
    }
    w
}

/// North and east offsets (m) of `to` from `from` at height `h` (m, up; -depth), from the
/// curvilinear-to-Cartesian relations `dn = (R_N + h) dL`, `de = (R_E + h) cos L dlambda`
/// (Groves 2013, eq. (2.111) integrated) with the radii and cos L taken at the mid latitude,
/// which makes the mapping second-order accurate: for offsets of a few km the error is
/// millimetres, so it is used for the re-anchored filter and for guidance legs alike.
pub fn ned_offset(from: &LatLon, to: &LatLon, h: f64) -> (f64, f64) {
    let mid = 0.5 * (from.lat + to.lat);
    let dn = (meridian_radius(mid) + h) * (to.lat - from.lat);
    let de = (transverse_radius(mid) + h) * Float::cos(mid) * wrap_lon(to.lon - from.lon);
    (dn, de)
}

/// The point north `dn` and east `de` (m) of `from` at height `h`: the inverse of
/// [`ned_offset`], solved by fixed-point iteration on the mid latitude (three passes reach
/// f64 round-off for offsets of tens of km).
pub fn offset_position(from: &LatLon, dn: f64, de: f64, h: f64) -> LatLon {
    let mut lat = from.lat + dn / (meridian_radius(from.lat) + h);
    for _ in 0..3 {
        let mid = 0.5 * (from.lat + lat);
        lat = from.lat + dn / (meridian_radius(mid) + h);
    }
    let mid = 0.5 * (from.lat + lat);
    let lon = from.lon + de / ((transverse_radius(mid) + h) * Float::cos(mid));
    LatLon {
        lat,
        lon: wrap_lon(lon),
    }
}
