//! Inter-UAV packets of paper 004 §3.2 (Fig. 3.2): a 4-byte header (type, source,
//! destination, unused), 4 bytes of padding, then up to 16 bytes of data. Decoding checks
//! every field: a malformed packet is an error value to drop and log, never a panic.
//!
//! sortie's choices where §3.2 is silent: data is little-endian; a point is two f64 (16
//! bytes); an election packet carries the highest id seen as 1 data byte (FloodMax needs it
//! for networks of diameter > 1; §3.2 says data is otherwise only for positions); destination
//! 255 is broadcast; the unused byte and the padding must be zero.

use glam::DVec2;

pub const HEADER_LEN: usize = 4;
pub const PADDING_LEN: usize = 4;
pub const MAX_DATA_LEN: usize = 16;
pub const BROADCAST: u8 = 255;

/// Message types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// FloodMax: the highest id the sender has seen.
    Election = 1,
    /// A UAV's initial position (the leader builds the formation from them).
    InitialPosition = 2,
    /// The next waypoint the leader assigns a follower.
    Waypoint = 3,
}

impl Kind {
    fn from_byte(b: u8) -> Option<Self> {
        match b {
            1 => Some(Kind::Election),
            2 => Some(Kind::InitialPosition),
            3 => Some(Kind::Waypoint),
            _ => None,
        }
    }
}

/// A decoded packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Packet {
    Election { source: u8, destination: u8, max_id: u8 },
    InitialPosition { source: u8, destination: u8, position: DVec2 },
    Waypoint { source: u8, destination: u8, waypoint: DVec2 },
}

/// Why bytes are not a packet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    #[error("{0} bytes: a packet has at least the 8-byte header and padding")]
    TooShort(usize),
    #[error("{0} bytes: a packet has at most 24")]
    TooLong(usize),
    #[error("unknown message type {0}")]
    UnknownKind(u8),
    #[error("the unused header byte is {0}, expected 0")]
    UnusedByte(u8),
    #[error("padding is not zero")]
    Padding,
    #[error("{kind:?} carries {expected} data bytes, found {found}")]
    DataLength { kind: Kind, expected: usize, found: usize },
    #[error("a coordinate is not finite")]
    NonFinite,
}

impl Packet {
    fn header(kind: Kind, source: u8, destination: u8) -> Vec<u8> {
        let mut b = vec![kind as u8, source, destination, 0];
        b.extend([0; PADDING_LEN]);
        b
    }

    pub fn encode(&self) -> Vec<u8> {
        match *self {
            Packet::Election { source, destination, max_id } => {
                let mut b = Self::header(Kind::Election, source, destination);
                b.push(max_id);
                b
            }
            Packet::InitialPosition { source, destination, position: p }
            | Packet::Waypoint { source, destination, waypoint: p } => {
                let kind = if matches!(self, Packet::Waypoint { .. }) { Kind::Waypoint } else { Kind::InitialPosition };
                let mut b = Self::header(kind, source, destination);
                b.extend(p.x.to_le_bytes());
                b.extend(p.y.to_le_bytes());
                b
            }
        }
    }

    pub fn decode(bytes: &[u8]) -> Result<Self, PacketError> {
        let n = bytes.len();
        if n < HEADER_LEN + PADDING_LEN {
            return Err(PacketError::TooShort(n));
        }
        if n > HEADER_LEN + PADDING_LEN + MAX_DATA_LEN {
            return Err(PacketError::TooLong(n));
        }
        let kind = Kind::from_byte(bytes[0]).ok_or(PacketError::UnknownKind(bytes[0]))?;
        let (source, destination) = (bytes[1], bytes[2]);
        if bytes[3] != 0 {
            return Err(PacketError::UnusedByte(bytes[3]));
        }
        if bytes[HEADER_LEN..HEADER_LEN + PADDING_LEN].iter().any(|b| *b != 0) {
            return Err(PacketError::Padding);
        }
        let data = &bytes[HEADER_LEN + PADDING_LEN..];
        let expected = if kind == Kind::Election { 1 } else { 16 };
        if data.len() != expected {
            return Err(PacketError::DataLength { kind, expected, found: data.len() });
        }
        Ok(match kind {
            Kind::Election => Packet::Election { source, destination, max_id: data[0] },
            Kind::InitialPosition | Kind::Waypoint => {
                let f = |i: usize| f64::from_le_bytes(data[i..i + 8].try_into().expect("8 bytes"));
                let p = DVec2::new(f(0), f(8));
                if !p.is_finite() {
                    return Err(PacketError::NonFinite);
                }
                if kind == Kind::Waypoint {
                    Packet::Waypoint { source, destination, waypoint: p }
                } else {
                    Packet::InitialPosition { source, destination, position: p }
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::rng::RandomStream;

    use super::*;

    #[test]
    fn every_kind_round_trips() {
        for p in [
            Packet::Election { source: 3, destination: BROADCAST, max_id: 7 },
            Packet::InitialPosition { source: 1, destination: 2, position: DVec2::new(-12.5, 1e6) },
            Packet::Waypoint { source: 7, destination: 3, waypoint: DVec2::new(0.1, -0.2) },
        ] {
            let b = p.encode();
            assert!(b.len() <= 24);
            assert_eq!(&b[3..8], &[0; 5], "unused byte and padding are zero");
            assert_eq!(Packet::decode(&b), Ok(p));
        }
    }

    #[test]
    fn malformed_packets_are_errors() {
        let good = Packet::Waypoint { source: 1, destination: 2, waypoint: DVec2::new(3.0, 4.0) }.encode();
        assert_eq!(Packet::decode(&good[..5]), Err(PacketError::TooShort(5)));
        assert_eq!(Packet::decode(&[good.clone(), vec![0]].concat()), Err(PacketError::TooLong(25)));
        let mut b = good.clone();
        b[0] = 9;
        assert_eq!(Packet::decode(&b), Err(PacketError::UnknownKind(9)));
        let mut b = good.clone();
        b[3] = 1;
        assert_eq!(Packet::decode(&b), Err(PacketError::UnusedByte(1)));
        let mut b = good.clone();
        b[6] = 1;
        assert_eq!(Packet::decode(&b), Err(PacketError::Padding));
        assert_eq!(
            Packet::decode(&good[..20]),
            Err(PacketError::DataLength { kind: Kind::Waypoint, expected: 16, found: 12 })
        );
        let mut b = good.clone();
        b[8..16].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(Packet::decode(&b), Err(PacketError::NonFinite));
    }

    /// Arbitrary bytes never panic the decoder, and whatever decodes re-encodes to the same
    /// bytes.
    #[test]
    fn random_bytes_never_panic() {
        let mut rng = RandomStream::new(9, "test/packets");
        for _ in 0..20_000 {
            let n = rng.below(30) as usize;
            let mut b: Vec<u8> = (0..n).map(|_| rng.below(256) as u8).collect();
            if n > 8 && rng.unit() < 0.5 {
                b[0] = 1 + rng.below(3) as u8;
                b[3..8].fill(0);
            }
            if let Ok(p) = Packet::decode(&b) {
                assert_eq!(p.encode(), b);
            }
        }
    }
}
