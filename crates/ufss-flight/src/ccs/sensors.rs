//! The CCS's sensor channels by name, the sensor frame read at the start of a cycle, and the
//! screening that holds the last good value of a channel whose reading is invalid, non-finite
//! or a wild point (seed paper, Fig. 2: sensors through the A/D into the CCS).

use crate::nav::LatLon;
use crate::Real;
use core::ops::{Index, IndexMut};

/// A sensor channel read by the CCS through the A/D converter. The discriminant is the
/// channel's index in [`PerSensor`] and its bit in `CcsTelemetry::sensor_faults`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sensor {
    /// Speed log: through-water speed (m/s).
    Speed,
    /// Compass heading, 0..2 pi (rad from true north).
    Heading,
    /// Pressure depth (m).
    Depth,
    /// Pitch (rad, nose up).
    Pitch,
    /// Roll (rad, starboard down).
    Roll,
    /// Roll rate p (rad/s).
    RollRate,
    /// Pitch rate q (rad/s).
    PitchRate,
    /// Yaw rate r (rad/s).
    YawRate,
    /// Battery monitor: state of charge (1 = full).
    Battery,
}

impl Sensor {
    /// Number of channels.
    pub const COUNT: usize = 9;
    /// Every channel, in index order.
    pub const ALL: [Sensor; Sensor::COUNT] = [
        Sensor::Speed,
        Sensor::Heading,
        Sensor::Depth,
        Sensor::Pitch,
        Sensor::Roll,
        Sensor::RollRate,
        Sensor::PitchRate,
        Sensor::YawRate,
        Sensor::Battery,
    ];

    /// Index (0..[`Sensor::COUNT`]) in [`Sensor::ALL`] and [`PerSensor`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The channel's bit in a fault mask (`1 << index`).
    pub const fn bit(self) -> u16 {
        1 << self.index()
    }

    /// The one spelling of the channel's name (event logs, scenario files).
    pub const fn name(self) -> &'static str {
        match self {
            Sensor::Speed => "speed",
            Sensor::Heading => "heading",
            Sensor::Depth => "depth",
            Sensor::Pitch => "pitch",
            Sensor::Roll => "roll",
            Sensor::RollRate => "roll_rate",
            Sensor::PitchRate => "pitch_rate",
            Sensor::YawRate => "yaw_rate",
            Sensor::Battery => "battery",
        }
    }

    /// SI unit of the channel's value.
    pub const fn unit(self) -> &'static str {
        match self {
            Sensor::Speed => "m/s",
            Sensor::Heading | Sensor::Pitch | Sensor::Roll => "rad",
            Sensor::Depth => "m",
            Sensor::RollRate | Sensor::PitchRate | Sensor::YawRate => "rad/s",
            Sensor::Battery => "1",
        }
    }

    /// The channel called `name` ([`Sensor::name`]).
    pub fn from_name(name: &str) -> Option<Sensor> {
        Sensor::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether the value is an angle on a circle (a difference is taken modulo one turn).
    pub const fn is_bearing(self) -> bool {
        matches!(self, Sensor::Heading)
    }
}

/// One value per [`Sensor`], indexed by it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerSensor<V>([V; Sensor::COUNT]);

impl<V> PerSensor<V> {
    /// `f(sensor)` for every sensor.
    pub fn from_fn(mut f: impl FnMut(Sensor) -> V) -> Self {
        Self(core::array::from_fn(|i| f(Sensor::ALL[i])))
    }

    /// `(sensor, value)` in index order.
    pub fn iter(&self) -> impl Iterator<Item = (Sensor, &V)> {
        Sensor::ALL.into_iter().zip(self.0.iter())
    }
}

impl<V: Copy> PerSensor<V> {
    /// The same value for every sensor.
    pub const fn splat(v: V) -> Self {
        Self([v; Sensor::COUNT])
    }
}

impl<V: Default> Default for PerSensor<V> {
    fn default() -> Self {
        Self::from_fn(|_| V::default())
    }
}

impl<V> Index<Sensor> for PerSensor<V> {
    type Output = V;
    fn index(&self, s: Sensor) -> &V {
        &self.0[s.index()]
    }
}

impl<V> IndexMut<Sensor> for PerSensor<V> {
    fn index_mut(&mut self, s: Sensor) -> &mut V {
        &mut self.0[s.index()]
    }
}

/// One sensor reading and whether the sensor vouches for it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reading<T> {
    /// The value (SI).
    pub value: T,
    /// False when the sensor flagged the sample (dropout, out of range).
    pub valid: bool,
}

impl<T: Real> Reading<T> {
    /// A valid reading.
    pub fn ok(value: T) -> Self {
        Self { value, valid: true }
    }
    /// A missing reading.
    pub fn missing() -> Self {
        Self {
            value: T::nan(),
            valid: false,
        }
    }
}

/// A position fix from the OMEGA or GPS receiver.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PositionFix {
    /// The fix.
    pub position: LatLon,
    /// Its one-sigma error per axis (m).
    pub sigma_m: f64,
}

/// The sensor frame read at the start of a cycle (SI: m/s, rad, m, rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorFrame<T> {
    /// The A/D channels' readings ([`Sensor::unit`]).
    pub analog: PerSensor<Reading<T>>,
    /// A position fix, when the receiver produced one this cycle.
    pub fix: Option<PositionFix>,
    /// An acoustic command word, when the command decoder received one this cycle
    /// ([`crate::acoustic`]).
    pub acoustic: Option<u32>,
}

/// Held sensor values and how many cycles each has been stale.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeldSensors<T> {
    /// Last good values.
    pub value: PerSensor<T>,
    /// Cycles since each was last good (0 = fresh this cycle).
    pub age: PerSensor<u32>,
    /// Whether each has ever been good.
    pub seen: PerSensor<bool>,
}

impl<T: Real> HeldSensors<T> {
    /// Screens one frame's readings: a valid, finite reading within the wild-point gate
    /// `max_step[s] * (age + 1)` of the last good value (a bearing: the difference wrapped to
    /// one turn) replaces it; any other is rejected and the last good value held. Returns the
    /// fault mask (bit [`Sensor::bit`] set for each rejected reading).
    pub fn screen(&mut self, readings: &PerSensor<Reading<T>>, max_step: &PerSensor<f64>) -> u16 {
        let mut faults = 0u16;
        for (s, r) in readings.iter() {
            let gate = max_step[s];
            let wild = self.seen[s] && gate.is_finite() && {
                let mut d = (r.value - self.value[s]).wide();
                if s.is_bearing() {
                    // Compass readings are in [0, 2 pi): one turn corrects the difference.
                    if d > core::f64::consts::PI {
                        d -= core::f64::consts::TAU;
                    } else if d < -core::f64::consts::PI {
                        d += core::f64::consts::TAU;
                    }
                }
                d.abs() > gate * (f64::from(self.age[s]) + 1.0)
            };
            if r.valid && r.value.is_finite() && !wild {
                self.value[s] = r.value;
                self.age[s] = 0;
                self.seen[s] = true;
            } else {
                self.age[s] = self.age[s].saturating_add(1);
                faults |= s.bit();
            }
        }
        faults
    }
}
