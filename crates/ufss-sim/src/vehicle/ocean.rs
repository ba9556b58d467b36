//! The ocean around the vehicle: temperature/salinity profile, sea-water density, hull
//! buoyancy against depth, and ocean current (uniform + depth profile + slow tidal variation).
use super::math::{interp, interp_slope, V3};
use super::params::G;

/// Sea-water state at one depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaterProperties {
    /// Temperature (deg C).
    pub temperature_c: f64,
    /// Practical salinity (psu).
    pub salinity_psu: f64,
    /// Gauge pressure (Pa).
    pub pressure_pa: f64,
    /// In-situ density (kg/m^3).
    pub density: f64,
}

/// Ocean model: a temperature and salinity profile, a linear equation of state with
/// compressibility, and the current.
///
/// Density (linearised equation of state about (T0, S0, p = 0), coefficients typical of
/// TEOS-10 near 10 degC, 35 psu; Vallis 2017, "Atmospheric and Oceanic Fluid Dynamics",
/// eq. (1.57)): `rho = rho0 (1 - a (T - T0) + b (S - S0) + p / K)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ocean {
    /// Density at (T0, S0, surface) (kg/m^3).
    pub rho0: f64,
    /// Reference temperature T0 (deg C).
    pub t0_c: f64,
    /// Reference salinity S0 (psu).
    pub s0_psu: f64,
    /// Thermal expansion coefficient a (1/K).
    pub thermal_expansion: f64,
    /// Haline contraction coefficient b (1/psu).
    pub haline_contraction: f64,
    /// Bulk modulus of sea water K (Pa); compressibility 1/K.
    pub bulk_modulus: f64,
    /// Profile depths (m, ascending).
    pub profile_depth_m: Vec<f64>,
    /// Temperature at the profile depths (deg C).
    pub profile_temperature_c: Vec<f64>,
    /// Salinity at the profile depths (psu).
    pub profile_salinity_psu: Vec<f64>,
    /// Uniform current (north, east, down) (m/s).
    pub current_uniform: V3,
    /// Depths of the current profile (m, ascending).
    pub current_profile_depth_m: Vec<f64>,
    /// Added current (north, east) at those depths (m/s).
    pub current_profile_ne: Vec<[f64; 2]>,
    /// Slow (tidal) variation: amplitude (north, east) (m/s).
    pub tidal_amplitude_ne: [f64; 2],
    /// Tidal period (s); 0 disables.
    pub tidal_period_s: f64,
}

impl Default for Ocean {
    /// A still, mid-latitude summer ocean: a thermocline from 18 degC at the surface to 6 degC
    /// at 300 m and 4 degC at 1000 m, salinity 35 psu, no current.
    fn default() -> Self {
        Self {
            rho0: 1027.0,
            t0_c: 10.0,
            s0_psu: 35.0,
            thermal_expansion: 1.7e-4,
            haline_contraction: 7.6e-4,
            bulk_modulus: 2.3e9,
            profile_depth_m: vec![0.0, 30.0, 100.0, 300.0, 1000.0],
            profile_temperature_c: vec![18.0, 17.0, 12.0, 6.0, 4.0],
            profile_salinity_psu: vec![35.0; 5],
            current_uniform: [0.0; 3],
            current_profile_depth_m: vec![],
            current_profile_ne: vec![],
            tidal_amplitude_ne: [0.0; 2],
            tidal_period_s: 0.0,
        }
    }
}

/// Densities (kg/m^3) an ocean's reference density may take: fresh water near 4 degC
/// (1000) to the densest sea water (about 1050 in deep, cold, salty basins), with margin.
pub const DENSITY_RANGE: (f64, f64) = (990.0, 1060.0);

impl Ocean {
    /// Checks the settings a model relies on: the reference density in [`DENSITY_RANGE`],
    /// and each profile with one value per depth. Called by [`super::Dynamics::new`], so
    /// every model is built on a checked ocean; the message names the setting.
    pub fn check(&self) -> Result<(), String> {
        let (lo, hi) = DENSITY_RANGE;
        if !(lo..=hi).contains(&self.rho0) {
            return Err(format!(
                "ocean: density {} kg/m^3 outside [{lo}, {hi}]",
                self.rho0
            ));
        }
        if self.current_profile_depth_m.len() != self.current_profile_ne.len() {
            return Err(
                "ocean: current_profile_depth_m and current_profile_ne need the same length".into(),
            );
        }
        let n = self.profile_depth_m.len();
        if n == 0 || self.profile_temperature_c.len() != n || self.profile_salinity_psu.len() != n {
            return Err("ocean: profile_depth_m, profile_temperature_c and profile_salinity_psu need the same, non-zero length".into());
        }
        Ok(())
    }

    /// An isothermal, isohaline ocean of constant density `rho` with no current
    /// (used for comparisons with models that assume constant density).
    pub fn uniform(rho: f64) -> Self {
        Self {
            rho0: rho,
            bulk_modulus: f64::INFINITY,
            profile_depth_m: vec![0.0],
            profile_temperature_c: vec![10.0],
            profile_salinity_psu: vec![35.0],
            ..Self::default()
        }
    }

    /// The default ocean for a vehicle whose net buoyancy is stated at `reference_density`:
    /// the standard sea-water profile ([`Ocean::default`]) for sea-water densities
    /// (1020-1030 kg/m^3), otherwise a uniform ocean of that density (e.g. the fresh-water
    /// 1000 kg/m^3 of Healey & Lienard's NPS AUV II), so that the vehicle is trimmed as
    /// its source describes.
    pub fn default_for(reference_density: f64) -> Self {
        if (1020.0..=1030.0).contains(&reference_density) {
            Self::default()
        } else {
            Self::uniform(reference_density)
        }
    }

    /// Water properties at depth `z` (m, down positive; clamped at the surface).
    pub fn water(&self, z: f64) -> WaterProperties {
        let z = z.max(0.0);
        let t = interp(&self.profile_depth_m, &self.profile_temperature_c, z);
        let s = interp(&self.profile_depth_m, &self.profile_salinity_psu, z);
        // Hydrostatic pressure with the reference density (error < 0.5 % for the increment).
        let p = self.rho0 * G * z;
        let density = self.rho0
            * (1.0 - self.thermal_expansion * (t - self.t0_c)
                + self.haline_contraction * (s - self.s0_psu)
                + p / self.bulk_modulus);
        WaterProperties {
            temperature_c: t,
            salinity_psu: s,
            pressure_pa: p,
            density,
        }
    }

    /// Current in NED (m/s) at depth `z` and time `t`.
    pub fn current_ned(&self, z: f64, t: f64) -> V3 {
        let mut c = self.current_uniform;
        if !self.current_profile_depth_m.is_empty() {
            let n: Vec<f64> = self.current_profile_ne.iter().map(|v| v[0]).collect();
            let e: Vec<f64> = self.current_profile_ne.iter().map(|v| v[1]).collect();
            c[0] += interp(&self.current_profile_depth_m, &n, z);
            c[1] += interp(&self.current_profile_depth_m, &e, z);
        }
        if self.tidal_period_s > 0.0 {
            let s = (2.0 * std::f64::consts::PI * t / self.tidal_period_s).sin();
            c[0] += self.tidal_amplitude_ne[0] * s;
            c[1] += self.tidal_amplitude_ne[1] * s;
        }
        c
    }

    /// Rate of change of the current seen by a vehicle at depth `z` moving down at `zdot`
    /// (NED, m/s^2): `dVc/dz * zdot + dVc/dt`.
    pub fn current_rate_ned(&self, z: f64, zdot: f64, t: f64) -> V3 {
        let mut d = [0.0; 3];
        if !self.current_profile_depth_m.is_empty() {
            let n: Vec<f64> = self.current_profile_ne.iter().map(|v| v[0]).collect();
            let e: Vec<f64> = self.current_profile_ne.iter().map(|v| v[1]).collect();
            d[0] += interp_slope(&self.current_profile_depth_m, &n, z) * zdot;
            d[1] += interp_slope(&self.current_profile_depth_m, &e, z) * zdot;
        }
        if self.tidal_period_s > 0.0 {
            let w = 2.0 * std::f64::consts::PI / self.tidal_period_s;
            let c = (w * t).cos() * w;
            d[0] += self.tidal_amplitude_ne[0] * c;
            d[1] += self.tidal_amplitude_ne[1] * c;
        }
        d
    }

    /// True when the current is zero everywhere and always (a fast path).
    pub fn is_still(&self) -> bool {
        self.current_uniform == [0.0; 3]
            && self.current_profile_ne.iter().all(|v| *v == [0.0; 2])
            && (self.tidal_period_s == 0.0 || self.tidal_amplitude_ne == [0.0; 2])
    }

    /// Displaced hull volume at depth `z` (m^3): the hull shrinks with pressure and
    /// temperature, `V = V0 (1 - kappa_h p) (1 + a_h (T - T_ref))`.
    pub fn hull_volume(&self, v0: f64, kappa_h: f64, alpha_h: f64, t_ref: f64, z: f64) -> f64 {
        Self::hull_volume_in(&self.water(z), v0, kappa_h, alpha_h, t_ref)
    }

    /// As [`Self::hull_volume`] for already evaluated water properties.
    #[inline]
    pub fn hull_volume_in(
        w: &WaterProperties,
        v0: f64,
        kappa_h: f64,
        alpha_h: f64,
        t_ref: f64,
    ) -> f64 {
        v0 * (1.0 - kappa_h * w.pressure_pa) * (1.0 + alpha_h * (w.temperature_c - t_ref))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_increases_with_depth_in_default_ocean() {
        let o = Ocean::default();
        let mut last = 0.0;
        for z in [0.0, 50.0, 100.0, 300.0, 500.0] {
            let r = o.water(z).density;
            assert!(r > last);
            last = r;
        }
        // 18 degC surface water is lighter than the reference (10 degC) water.
        assert!(o.water(0.0).density < o.rho0);
    }

    #[test]
    fn current_profile_interpolates_and_differentiates() {
        let o = Ocean {
            current_profile_depth_m: vec![0.0, 100.0],
            current_profile_ne: vec![[0.5, 0.0], [0.0, 0.0]],
            ..Ocean::default()
        };
        assert!((o.current_ned(50.0, 0.0)[0] - 0.25).abs() < 1e-12);
        assert!((o.current_rate_ned(50.0, 1.0, 0.0)[0] + 0.005).abs() < 1e-12);
    }
}
