//! The acoustic command link's vehicle end: the command decoder and the transponder's status
//! reply.
//!
//! The seed paper's vehicle runs its mission from the table alone; a support ship can still
//! talk to a submerged vehicle through an acoustic transponder and command decoder, the
//! usual arrangement on vehicles of the period and since. The vocabulary is deliberately
//! small: abort and surface, a new depth, a new heading, skip to the next waypoint, and a
//! status ping that the transponder answers with the vehicle's depth and position estimate.
//!
//! # Command word
//!
//! One command is one 32-bit word, sent and received whole:
//!
//! ```text
//!  31    28 27                  8 7        0
//! +--------+---------------------+----------+
//! | opcode |   argument (20 bit) |  CRC-8   |
//! +--------+---------------------+----------+
//! ```
//!
//! The CRC is CRC-8/SMBUS (polynomial 0x07) over the upper three bytes, so any single-bit and
//! every burst of up to 8 bits in error is detected; the decoder refuses such a word, as it
//! refuses an unknown opcode or an argument out of its range. Arguments: depth in 0.1 ft
//! (0..=1500 ft), heading in 0.01 deg (0..36000); the other commands carry 0.
//!
//! # Status reply
//!
//! Four words: a header (opcode [`OP_STATUS_REPLY`], the CCS mode code, the target waypoint
//! index, CRC-8 of the upper three bytes), latitude and longitude as signed 1e-7 deg (1.1 cm)
//! and depth as 0.01 ft in the low 24 bits with the header's CRC of the three body words
//! folded in the top byte. [`StatusReply::decode`] checks both CRCs.

use crate::nav::LatLon;
use crc::{Crc, CRC_8_SMBUS};

/// CRC-8/SMBUS (poly 0x07, init 0, no reflection), the `crc` crate's catalogue entry.
const CRC8: Crc<u8> = Crc::<u8>::new(&CRC_8_SMBUS);

/// Opcode: abort the mission and surface.
pub const OP_ABORT: u8 = 0x1;
/// Opcode: new depth command.
pub const OP_NEW_DEPTH: u8 = 0x2;
/// Opcode: new heading command.
pub const OP_NEW_HEADING: u8 = 0x3;
/// Opcode: skip to the next waypoint.
pub const OP_SKIP: u8 = 0x4;
/// Opcode: status ping.
pub const OP_PING: u8 = 0x5;
/// Opcode of the transponder's status reply header.
pub const OP_STATUS_REPLY: u8 = 0xA;

use crate::units::FT;
/// Largest depth a command can carry (ft): the UFSS's deepest operating depth (paper,
/// "Research Vehicle Overview": 25 to 1500 ft).
pub const MAX_COMMAND_DEPTH_FT: f64 = 1500.0;
const ARG_MAX: u32 = (1 << 20) - 1;

/// A command the support ship can send.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AcousticCommand {
    /// Abort the mission and surface with positive buoyancy (latched, like a safety breach).
    AbortSurface,
    /// Hold this depth (m) instead of the table's until the leg ends.
    NewDepth {
        /// Depth (m), 0..=1500 ft.
        depth_m: f64,
    },
    /// Hold this heading (rad from true north) instead of the guidance's until the leg ends.
    NewHeading {
        /// Heading (rad), 0..2 pi.
        heading_rad: f64,
    },
    /// Give up the waypoint being steered to and go on to the next one.
    SkipWaypoint,
    /// Ask for the transponder's status reply.
    StatusPing,
}

impl AcousticCommand {
    /// The command's opcode.
    pub const fn opcode(&self) -> u8 {
        match self {
            AcousticCommand::AbortSurface => OP_ABORT,
            AcousticCommand::NewDepth { .. } => OP_NEW_DEPTH,
            AcousticCommand::NewHeading { .. } => OP_NEW_HEADING,
            AcousticCommand::SkipWaypoint => OP_SKIP,
            AcousticCommand::StatusPing => OP_PING,
        }
    }

    /// The command's name in scenario files and logs.
    pub const fn name(&self) -> &'static str {
        match self {
            AcousticCommand::AbortSurface => "abort",
            AcousticCommand::NewDepth { .. } => "new_depth",
            AcousticCommand::NewHeading { .. } => "new_heading",
            AcousticCommand::SkipWaypoint => "skip_waypoint",
            AcousticCommand::StatusPing => "status_ping",
        }
    }

    /// The command word (see the module documentation). A depth or heading out of range, or
    /// not finite, is refused.
    pub fn encode(&self) -> Result<u32, DecodeError> {
        let arg = match *self {
            AcousticCommand::NewDepth { depth_m } => {
                let ft = depth_m / FT;
                if !(ft.is_finite() && (0.0..=MAX_COMMAND_DEPTH_FT).contains(&ft)) {
                    return Err(DecodeError::DepthOutOfRange);
                }
                round_u32(ft * 10.0)
            }
            AcousticCommand::NewHeading { heading_rad } => {
                if !heading_rad.is_finite() {
                    return Err(DecodeError::HeadingOutOfRange);
                }
                let deg = crate::guidance::wrap_2pi(heading_rad).to_degrees();
                round_u32(deg * 100.0) % 36000
            }
            _ => 0,
        };
        Ok(seal(self.opcode(), arg))
    }
}

fn round_u32(x: f64) -> u32 {
    // x is finite and within 0..=ARG_MAX here; +0.5 and truncation is round-half-up.
    let r = x + 0.5;
    if r <= 0.0 {
        0
    } else if r >= ARG_MAX as f64 {
        ARG_MAX
    } else {
        r as u32
    }
}

fn seal(opcode: u8, arg: u32) -> u32 {
    let upper = (u32::from(opcode & 0xF) << 28) | ((arg & ARG_MAX) << 8);
    let b = upper.to_be_bytes();
    upper | u32::from(CRC8.checksum(&b[..3]))
}

/// Why a received word was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The CRC does not match: the word was damaged in transit.
    Checksum,
    /// No command has this opcode.
    UnknownOpcode(u8),
    /// A depth beyond 1500 ft (or, in the CCS, beyond the mission's maximum depth).
    DepthOutOfRange,
    /// A heading of 360 deg or more.
    HeadingOutOfRange,
    /// A command that carries no argument arrived with one.
    UnexpectedArgument,
}

impl DecodeError {
    /// Telemetry code (1..=5).
    pub const fn code(self) -> u8 {
        match self {
            DecodeError::Checksum => 1,
            DecodeError::UnknownOpcode(_) => 2,
            DecodeError::DepthOutOfRange => 3,
            DecodeError::HeadingOutOfRange => 4,
            DecodeError::UnexpectedArgument => 5,
        }
    }
}

/// Decodes a received command word (see the module documentation).
pub fn decode(word: u32) -> Result<AcousticCommand, DecodeError> {
    let b = word.to_be_bytes();
    if CRC8.checksum(&b[..3]) != b[3] {
        return Err(DecodeError::Checksum);
    }
    let opcode = (word >> 28) as u8;
    let arg = (word >> 8) & ARG_MAX;
    let bare = |c: AcousticCommand| {
        if arg == 0 {
            Ok(c)
        } else {
            Err(DecodeError::UnexpectedArgument)
        }
    };
    match opcode {
        OP_ABORT => bare(AcousticCommand::AbortSurface),
        OP_NEW_DEPTH => {
            let ft = f64::from(arg) / 10.0;
            if ft > MAX_COMMAND_DEPTH_FT {
                Err(DecodeError::DepthOutOfRange)
            } else {
                Ok(AcousticCommand::NewDepth { depth_m: ft * FT })
            }
        }
        OP_NEW_HEADING => {
            if arg >= 36000 {
                Err(DecodeError::HeadingOutOfRange)
            } else {
                Ok(AcousticCommand::NewHeading {
                    heading_rad: (f64::from(arg) / 100.0).to_radians(),
                })
            }
        }
        OP_SKIP => bare(AcousticCommand::SkipWaypoint),
        OP_PING => bare(AcousticCommand::StatusPing),
        other => Err(DecodeError::UnknownOpcode(other)),
    }
}

/// The transponder's answer to a status ping: what the CCS believes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StatusReply {
    /// Measured (screened) depth (m).
    pub depth_m: f64,
    /// Estimated position.
    pub position: LatLon,
    /// CCS mode code (`CcsMode::code`).
    pub mode: u8,
    /// Target waypoint index (saturated at 255).
    pub leg: u8,
}

/// Why a status reply could not be encoded or was refused on decoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyError {
    /// A CRC does not match or the header is not a reply's.
    Damaged,
    /// A value cannot be represented (not finite, or depth beyond 167,772 ft).
    OutOfRange,
}

impl StatusReply {
    /// The four reply words (see the module documentation).
    pub fn encode(&self) -> Result<[u32; 4], ReplyError> {
        let lat = self.position.lat_deg() * 1e7;
        let lon = self.position.lon_deg() * 1e7;
        let d = self.depth_m / FT * 100.0;
        if !(lat.is_finite() && lon.is_finite() && (0.0..16_777_215.0).contains(&d)) {
            return Err(ReplyError::OutOfRange);
        }
        let w1 = (round_i64(lat) as i32) as u32;
        let w2 = (round_i64(lon) as i32) as u32;
        let depth = (d + 0.5) as u32 & 0x00FF_FFFF;
        let mut body = [0u8; 11];
        body[..4].copy_from_slice(&w1.to_be_bytes());
        body[4..8].copy_from_slice(&w2.to_be_bytes());
        body[8..].copy_from_slice(&depth.to_be_bytes()[1..]);
        let w3 = (u32::from(CRC8.checksum(&body)) << 24) | depth;
        let upper = (u32::from(OP_STATUS_REPLY) << 28)
            | (u32::from(self.mode) << 16)
            | (u32::from(self.leg) << 8);
        let hb = upper.to_be_bytes();
        let w0 = upper | u32::from(CRC8.checksum(&hb[..3]));
        Ok([w0, w1, w2, w3])
    }

    /// Decodes the four reply words, checking both CRCs.
    pub fn decode(words: &[u32; 4]) -> Result<Self, ReplyError> {
        let hb = words[0].to_be_bytes();
        if CRC8.checksum(&hb[..3]) != hb[3] || (words[0] >> 28) as u8 != OP_STATUS_REPLY {
            return Err(ReplyError::Damaged);
        }
        let depth = words[3] & 0x00FF_FFFF;
        let mut body = [0u8; 11];
        body[..4].copy_from_slice(&words[1].to_be_bytes());
        body[4..8].copy_from_slice(&words[2].to_be_bytes());
        body[8..].copy_from_slice(&depth.to_be_bytes()[1..]);
        if CRC8.checksum(&body) != (words[3] >> 24) as u8 {
            return Err(ReplyError::Damaged);
        }
        let lat = f64::from(words[1] as i32) * 1e-7;
        let lon = f64::from(words[2] as i32) * 1e-7;
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return Err(ReplyError::Damaged);
        }
        Ok(Self {
            depth_m: f64::from(depth) / 100.0 * FT,
            position: LatLon::from_deg(lat, lon),
            mode: hb[1],
            leg: hb[2],
        })
    }
}

fn round_i64(x: f64) -> i64 {
    // |x| <= 1.8e9 here (degrees * 1e7), well inside i64.
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    r as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_round_trips() {
        let cmds = [
            AcousticCommand::AbortSurface,
            AcousticCommand::NewDepth {
                depth_m: 250.0 * FT,
            },
            AcousticCommand::NewDepth { depth_m: 0.0 },
            AcousticCommand::NewDepth {
                depth_m: 1500.0 * FT,
            },
            AcousticCommand::NewHeading {
                heading_rad: 123.45f64.to_radians(),
            },
            AcousticCommand::NewHeading {
                heading_rad: -10f64.to_radians(),
            },
            AcousticCommand::SkipWaypoint,
            AcousticCommand::StatusPing,
        ];
        for c in cmds {
            let w = c.encode().unwrap();
            let d = decode(w).unwrap();
            assert_eq!(d.opcode(), c.opcode());
            match (c, d) {
                (
                    AcousticCommand::NewDepth { depth_m: a },
                    AcousticCommand::NewDepth { depth_m: b },
                ) => assert!((a - b).abs() <= 0.05 * FT + 1e-12, "{a} {b}"),
                (
                    AcousticCommand::NewHeading { heading_rad: a },
                    AcousticCommand::NewHeading { heading_rad: b },
                ) => {
                    let e = crate::autopilot::wrap_pi(a - b);
                    assert!(e.abs() <= 0.005f64.to_radians() + 1e-12, "{a} {b}");
                }
                _ => assert_eq!(c, d),
            }
        }
    }

    #[test]
    fn every_single_bit_error_is_refused() {
        let w = AcousticCommand::NewDepth {
            depth_m: 300.0 * FT,
        }
        .encode()
        .unwrap();
        for bit in 0..32 {
            assert_eq!(
                decode(w ^ (1 << bit)),
                Err(DecodeError::Checksum),
                "bit {bit}"
            );
        }
    }

    #[test]
    fn bad_arguments_and_opcodes_are_refused() {
        assert_eq!(
            AcousticCommand::NewDepth {
                depth_m: 1600.0 * FT
            }
            .encode(),
            Err(DecodeError::DepthOutOfRange)
        );
        assert_eq!(
            AcousticCommand::NewDepth { depth_m: f64::NAN }.encode(),
            Err(DecodeError::DepthOutOfRange)
        );
        assert_eq!(
            AcousticCommand::NewHeading {
                heading_rad: f64::INFINITY
            }
            .encode(),
            Err(DecodeError::HeadingOutOfRange)
        );
        // Well-sealed words with bad contents.
        assert_eq!(
            decode(seal(OP_NEW_DEPTH, 15001)),
            Err(DecodeError::DepthOutOfRange)
        );
        assert_eq!(
            decode(seal(OP_NEW_HEADING, 36000)),
            Err(DecodeError::HeadingOutOfRange)
        );
        assert_eq!(
            decode(seal(OP_PING, 1)),
            Err(DecodeError::UnexpectedArgument)
        );
        assert_eq!(decode(seal(0xF, 0)), Err(DecodeError::UnknownOpcode(0xF)));
        assert_eq!(decode(seal(0, 0)), Err(DecodeError::UnknownOpcode(0)));
        assert_eq!(decode(0), Err(DecodeError::UnknownOpcode(0)));
    }

    #[test]
    fn status_reply_round_trips_and_detects_damage() {
        let r = StatusReply {
            depth_m: 200.0 * FT,
            position: LatLon::from_deg(36.702_123_4, -122.034_567_8),
            mode: 2,
            leg: 3,
        };
        let w = r.encode().unwrap();
        let d = StatusReply::decode(&w).unwrap();
        assert_eq!((d.mode, d.leg), (2, 3));
        assert!((d.depth_m - r.depth_m).abs() < 0.006 * FT);
        assert!((d.position.lat_deg() - 36.702_123_4).abs() < 1e-7);
        assert!((d.position.lon_deg() + 122.034_567_8).abs() < 1e-7);
        for i in 0..4 {
            for bit in [0, 7, 13, 23, 31] {
                let mut x = w;
                x[i] ^= 1 << bit;
                assert_eq!(
                    StatusReply::decode(&x),
                    Err(ReplyError::Damaged),
                    "{i} {bit}"
                );
            }
        }
        let bad = StatusReply {
            depth_m: f64::NAN,
            ..r
        };
        assert_eq!(bad.encode(), Err(ReplyError::OutOfRange));
    }
}
