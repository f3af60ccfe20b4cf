//! Test tables: the one builder of in-memory gait tables for every crate's tests, benches and
//! checks (feature `testing`, which implies `std`).
//!
//! A [`TableSpec`] owns what a [`GaitTable`] borrows (names, sample rows), so a test writes the
//! table it means in a few lines and gets the bytes through the real encoder
//! ([`GaitTable::encode_to_vec`], which validates): what a player or a tool reads from it is
//! exactly what it would read from a learned table. Nothing here is used by the product.
//!
//! ```
//! use shared::testing::{JointSpec, TableSpec};
//! use shared::ServoModel;
//! // Two AX-12A joints at mid-range, ±1 rad, 6 rad/s; an 8-sample, 0.8 s stride.
//! let spec = TableSpec::from_fn(vec![JointSpec::centred(ServoModel::Ax12a); 2], 8, 800_000,
//!     |j, k| if j == 0 { 0.1 * k as f32 } else { -0.1 * k as f32 });
//! let bytes = spec.encode();
//! let table = shared::decode(&bytes).unwrap();
//! assert_eq!(table.joints[1].servo_id, 2);
//! assert_eq!(table.stride.samples.get(3, 1), -0.3);
//! ```

use std::string::String;
use std::vec::Vec;

use crate::{
    Direction, EncodeError, GaitTable, JointDescriptor, Provenance, SampleBlock, Segment,
    ServoModel,
};

/// One joint of a test table; becomes a [`JointDescriptor`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// The joint's name; empty: `j<index>`.
    pub name: String,
    /// The servo id; 0: `index + 1`.
    pub servo_id: u8,
    /// The servo model.
    pub model: ServoModel,
    /// Servo ticks at 0 rad.
    pub zero_offset: i32,
    /// Whether positive angles are positive ticks.
    pub direction: Direction,
    /// Servo ticks per radian.
    pub ticks_per_rad: f32,
    /// Lowest angle, rad.
    pub min: f32,
    /// Highest angle, rad.
    pub max: f32,
    /// Velocity limit, rad/s.
    pub velocity: f32,
}

impl JointSpec {
    /// A joint of `model` with its zero at mid-range (ticks `(lo + hi + 1) / 2`), the model's
    /// nominal resolution, positive direction, limits ±1 rad and 6 rad/s (below every model's
    /// no-load speed). Default name and id.
    ///
    /// # Panics
    /// For [`ServoModel::Unknown`] (no tick range to centre in).
    #[must_use]
    pub fn centred(model: ServoModel) -> Self {
        let (lo, hi) = model.tick_range().expect("a known servo model");
        Self {
            name: String::new(),
            servo_id: 0,
            model,
            zero_offset: (lo + hi + 1) / 2,
            direction: Direction::Positive,
            ticks_per_rad: model.nominal_ticks_per_rad().expect("a known servo model"),
            min: -1.0,
            max: 1.0,
            velocity: 6.0,
        }
    }

    /// The same joint named `name`.
    #[must_use]
    pub fn named(mut self, name: &str) -> Self {
        self.name = name.into();
        self
    }

    /// The same joint on servo `id`.
    #[must_use]
    pub fn id(mut self, id: u8) -> Self {
        self.servo_id = id;
        self
    }

    /// The same joint turning in `direction`.
    #[must_use]
    pub fn direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// The same joint with limits `[min, max]` rad.
    #[must_use]
    pub fn limits(mut self, min: f32, max: f32) -> Self {
        (self.min, self.max) = (min, max);
        self
    }

    /// The same joint with velocity limit `velocity` rad/s.
    #[must_use]
    pub fn velocity(mut self, velocity: f32) -> Self {
        self.velocity = velocity;
        self
    }

    /// The same joint with zero offset `ticks`.
    #[must_use]
    pub fn zero(mut self, ticks: i32) -> Self {
        self.zero_offset = ticks;
        self
    }
}

/// `n` joints of `model` (as [`JointSpec::centred`]) with alternating directions: joint 0
/// positive, joint 1 negative, …
#[must_use]
pub fn alternating_joints(n: usize, model: ServoModel) -> Vec<JointSpec> {
    (0..n)
        .map(|j| {
            JointSpec::centred(model).direction(if j % 2 == 0 {
                Direction::Positive
            } else {
                Direction::Negative
            })
        })
        .collect()
}

/// Sample rows (one row per sample, one value per joint) of `samples` samples for `joints`
/// joints, row `k` column `j` being `angle(j, k)`.
#[must_use]
pub fn rows(joints: usize, samples: usize, angle: impl Fn(usize, usize) -> f32) -> Vec<Vec<f32>> {
    (0..samples)
        .map(|k| (0..joints).map(|j| angle(j, k)).collect())
        .collect()
}

/// The player's benchmark table (`player/benches/tick.rs`, and the one `player/checks/m4_count`
/// embeds): 23 joints of `model` with their zero at `zero` ticks, alternating directions, ±1 rad,
/// 6 rad/s; 40 samples of `0.4 sin(2π (k/40 + 0.07 j))` over 1.6 s.
#[must_use]
pub fn bench_table(model: ServoModel, zero: i32) -> Vec<u8> {
    bench_table_with_samples(model, zero, 40)
}

/// [`bench_table`] with `samples` stride samples over the same 1.6 s (e.g. to show that the
/// player's per-tick cost does not depend on the sample count).
pub fn bench_table_with_samples(model: ServoModel, zero: i32, samples: usize) -> Vec<u8> {
    const JOINTS: usize = 23;
    let joints = alternating_joints(JOINTS, model)
        .into_iter()
        .map(|j| j.zero(zero))
        .collect();
    TableSpec::from_fn(joints, samples, 1_600_000, |j, k| {
        let phase = (k as f32 / samples as f32 + j as f32 * 0.07) * core::f32::consts::TAU;
        0.4 * phase.sin()
    })
    .with_robot("re")
    .with_provenance("bench", 0)
    .encode()
}

/// A whole test table: joints, stride and optional start/stop segments as sample rows (one row
/// per sample, one value per joint, rad), key poses, robot name and provenance algorithm.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSpec {
    /// The robot's name.
    pub robot: String,
    /// The joints, in table order.
    pub joints: Vec<JointSpec>,
    /// Stride rows.
    pub stride: Vec<Vec<f32>>,
    /// Stride duration, µs.
    pub stride_us: u32,
    /// Start segment rows and duration (µs).
    pub start: Option<(Vec<Vec<f32>>, u32)>,
    /// Stop segment rows and duration (µs).
    pub stop: Option<(Vec<Vec<f32>>, u32)>,
    /// Key-pose stride sample indices.
    pub key_poses: Vec<u16>,
    /// Provenance: algorithm name.
    pub algorithm: String,
    /// Provenance: seed.
    pub seed: u64,
}

impl TableSpec {
    /// A table of `joints` with the stride `stride` (rows) lasting `stride_us`; robot `"test"`,
    /// no start/stop segments, no key poses, provenance `"test"`, seed 0.
    #[must_use]
    pub fn new(joints: Vec<JointSpec>, stride: Vec<Vec<f32>>, stride_us: u32) -> Self {
        Self {
            robot: "test".into(),
            joints,
            stride,
            stride_us,
            start: None,
            stop: None,
            key_poses: Vec::new(),
            algorithm: "test".into(),
            seed: 0,
        }
    }

    /// [`new`](Self::new) with `samples` stride rows given by `angle(joint, sample)`.
    #[must_use]
    pub fn from_fn(
        joints: Vec<JointSpec>,
        samples: usize,
        stride_us: u32,
        angle: impl Fn(usize, usize) -> f32,
    ) -> Self {
        let n = joints.len();
        Self::new(joints, rows(n, samples, angle), stride_us)
    }

    /// The same table with a start segment.
    #[must_use]
    pub fn with_start(mut self, rows: Vec<Vec<f32>>, duration_us: u32) -> Self {
        self.start = Some((rows, duration_us));
        self
    }

    /// The same table with a stop segment.
    #[must_use]
    pub fn with_stop(mut self, rows: Vec<Vec<f32>>, duration_us: u32) -> Self {
        self.stop = Some((rows, duration_us));
        self
    }

    /// The same table with key poses `key_poses`.
    #[must_use]
    pub fn with_key_poses(mut self, key_poses: &[u16]) -> Self {
        self.key_poses = key_poses.to_vec();
        self
    }

    /// The same table for robot `robot`.
    #[must_use]
    pub fn with_robot(mut self, robot: &str) -> Self {
        self.robot = robot.into();
        self
    }

    /// The same table with provenance `algorithm` and `seed`.
    #[must_use]
    pub fn with_provenance(mut self, algorithm: &str, seed: u64) -> Self {
        self.algorithm = algorithm.into();
        self.seed = seed;
        self
    }

    /// The encoded table (header, postcard body, CRC-32).
    ///
    /// # Panics
    /// If the encoder rejects the table (use [`try_encode`](Self::try_encode) to see why).
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        match self.try_encode() {
            Ok(bytes) => bytes,
            Err(e) => panic!("test table rejected: {e}"),
        }
    }

    /// The encoded table, or the encoder's error (validation included).
    ///
    /// # Errors
    /// What [`GaitTable::encode_to_vec`] gives (validation included).
    ///
    /// # Panics
    /// For a spec no table can hold whatever its values: more joints or key poses than the
    /// format's capacity, a sample row whose width is not the joint count.
    pub fn try_encode(&self) -> Result<Vec<u8>, EncodeError> {
        let n = self.joints.len();
        let names: Vec<String> = self
            .joints
            .iter()
            .enumerate()
            .map(|(j, s)| {
                if s.name.is_empty() {
                    std::format!("j{j}")
                } else {
                    s.name.clone()
                }
            })
            .collect();
        let mut joints = heapless::Vec::new();
        for (j, (s, name)) in self.joints.iter().zip(&names).enumerate() {
            let d = JointDescriptor {
                name,
                servo_id: if s.servo_id == 0 {
                    u8::try_from(j + 1).unwrap_or(u8::MAX)
                } else {
                    s.servo_id
                },
                servo_model: s.model,
                zero_offset: s.zero_offset,
                direction: s.direction,
                ticks_per_rad: s.ticks_per_rad,
                min_angle: s.min,
                max_angle: s.max,
                max_velocity: s.velocity,
            };
            if joints.push(d).is_err() {
                spec_error("more joints than shared::limits::MAX_JOINTS");
            }
        }
        let stride = bytes_of(&self.stride, n);
        let start = self.start.as_ref().map(|(r, d)| (bytes_of(r, n), *d));
        let stop = self.stop.as_ref().map(|(r, d)| (bytes_of(r, n), *d));
        let mut key_poses = heapless::Vec::new();
        for &k in &self.key_poses {
            if key_poses.push(k).is_err() {
                spec_error("more key poses than the format holds");
            }
        }
        let table = GaitTable {
            robot: &self.robot,
            joints,
            stride: segment(&stride, self.stride_us, n),
            start: start.as_ref().map(|(b, d)| segment(b, *d, n)),
            stop: stop.as_ref().map(|(b, d)| segment(b, *d, n)),
            key_poses,
            provenance: Provenance {
                algorithm: &self.algorithm,
                seed: self.seed,
                upsilon: 0.0,
                learner_version: "0",
            },
        };
        table.encode_to_vec()
    }
}

fn segment(bytes: &[u8], duration_us: u32, joints: usize) -> Segment<'_> {
    Segment {
        duration_us,
        samples: SampleBlock::new(bytes, joints)
            .unwrap_or_else(|| spec_error("sample rows of a table without joints")),
    }
}

/// A spec no table can hold: a bug in the test that wrote it.
fn spec_error(what: &str) -> ! {
    panic!("test table spec: {what}")
}

fn bytes_of(rows: &[Vec<f32>], joints: usize) -> Vec<u8> {
    if let Some((k, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != joints) {
        spec_error(&std::format!(
            "sample row {k} has {} values for {joints} joints",
            r.len()
        ));
    }
    rows.iter()
        .flat_map(|r| r.iter().flat_map(|v| v.to_le_bytes()))
        .collect()
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the samples round-trip exactly
mod tests {
    use super::*;

    #[test]
    fn a_spec_decodes_to_what_it_says() {
        let spec = TableSpec::from_fn(
            alternating_joints(3, ServoModel::Mx28),
            5,
            500_000,
            |j, k| 0.01 * (10 * j + k) as f32,
        )
        .with_stop(rows(3, 2, |_, _| 0.0), 200_000)
        .with_key_poses(&[0, 3]);
        let bytes = spec.encode();
        let t = crate::decode(&bytes).unwrap();
        assert_eq!(t.robot, "test");
        assert_eq!(t.joints.len(), 3);
        for (j, d) in t.joints.iter().enumerate() {
            assert_eq!(d.name, std::format!("j{j}"));
            assert_eq!(usize::from(d.servo_id), j + 1);
            // MX-28: ticks 0..=4095, so mid-range is 2048.
            assert_eq!(d.zero_offset, 2048);
            let expected = if j % 2 == 0 {
                Direction::Positive
            } else {
                Direction::Negative
            };
            assert_eq!(d.direction, expected);
        }
        assert_eq!(t.stride.sample_count(), 5);
        assert_eq!(t.stride.samples.get(4, 2), 0.01 * 24.0);
        assert!(t.start.is_none());
        assert_eq!(t.stop.map(|s| s.sample_count()), Some(2));
        assert_eq!(t.key_poses.as_slice(), &[0, 3]);
    }

    #[test]
    fn an_invalid_table_is_the_encoders_error() {
        // A limit beyond the model's range is the validator's to reject, not a panic.
        let mut joint = JointSpec::centred(ServoModel::Ax12a);
        joint.min = -10.0;
        let spec = TableSpec::from_fn(vec![joint], 4, 400_000, |_, _| 0.0);
        assert!(matches!(spec.try_encode(), Err(EncodeError::Invalid(_))));
    }

    #[test]
    #[should_panic(expected = "sample row 1 has 1 values for 2 joints")]
    fn a_row_of_the_wrong_width_is_the_tests_bug() {
        let mut spec =
            TableSpec::from_fn(alternating_joints(2, ServoModel::Ax12a), 3, 1, |_, _| 0.0);
        spec.stride[1].pop();
        let _ = spec.try_encode();
    }
}
