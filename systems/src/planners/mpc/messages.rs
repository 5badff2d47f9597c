//! The packet an `mpc` UAV broadcasts every tick (§4.4, distributed coordination): its
//! predicted positions over the horizon, p₀ (now) … p_N. Little-endian:
//! `b"MPC1"`, UAV id (u32), point count (u16), then count × (x, y) as f64.

use glam::DVec2;

const MAGIC: &[u8; 4] = b"MPC1";
/// Points in one packet at most (a horizon of 200 steps, and its start).
pub const MAX_POINTS: usize = 201;

#[derive(Debug, Clone, PartialEq)]
pub struct PredictedTrajectory {
    pub uav_id: u32,
    pub points: Vec<DVec2>,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    #[error("not an MPC trajectory packet (expected it to start with MPC1)")]
    NotMpc,
    #[error("expected {expected} bytes for {points} points, found {found}")]
    Length { points: usize, expected: usize, found: usize },
    #[error("expected at most {MAX_POINTS} points, found {0}")]
    TooManyPoints(usize),
    #[error("a point is not finite")]
    NonFinite,
}

impl PredictedTrajectory {
    pub fn encode(&self) -> Vec<u8> {
        let count = self.points.len().min(MAX_POINTS);
        let mut out = Vec::with_capacity(10 + 16 * count);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&self.uav_id.to_le_bytes());
        out.extend_from_slice(&(count as u16).to_le_bytes());
        for p in &self.points[..count] {
            out.extend_from_slice(&p.x.to_le_bytes());
            out.extend_from_slice(&p.y.to_le_bytes());
        }
        out
    }

    pub fn decode(bytes: &[u8]) -> Result<Self, PacketError> {
        if bytes.len() < 10 || &bytes[..4] != MAGIC {
            return Err(PacketError::NotMpc);
        }
        let uav_id = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
        let points = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        if points > MAX_POINTS {
            return Err(PacketError::TooManyPoints(points));
        }
        let expected = 10 + 16 * points;
        if bytes.len() != expected {
            return Err(PacketError::Length { points, expected, found: bytes.len() });
        }
        let f = |at: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[at..at + 8]);
            f64::from_le_bytes(b)
        };
        let points: Vec<DVec2> = (0..points).map(|i| DVec2::new(f(10 + 16 * i), f(18 + 16 * i))).collect();
        if !points.iter().all(|p| p.is_finite()) {
            return Err(PacketError::NonFinite);
        }
        Ok(Self { uav_id, points })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_refuses_what_is_malformed() {
        let t = PredictedTrajectory { uav_id: 7, points: vec![DVec2::new(1.5, -2.0), DVec2::new(3.0, 4.25)] };
        let bytes = t.encode();
        assert_eq!(PredictedTrajectory::decode(&bytes), Ok(t));
        assert_eq!(PredictedTrajectory::decode(&bytes[..bytes.len() - 1]), Err(PacketError::Length { points: 2, expected: 42, found: 41 }));
        assert_eq!(PredictedTrajectory::decode(b"XPC1\0\0\0\0\0\0"), Err(PacketError::NotMpc));
        let mut huge = bytes.clone();
        huge[8] = 0xff;
        huge[9] = 0xff;
        assert_eq!(PredictedTrajectory::decode(&huge), Err(PacketError::TooManyPoints(65535)));
        let mut nan = bytes;
        nan[10..18].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(PredictedTrajectory::decode(&nan), Err(PacketError::NonFinite));
    }
}
