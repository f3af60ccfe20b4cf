//! The gait-table format pinned by bytes: a golden table with every field set, its layout checked
//! field by field against `FORMAT.md`, every truncation and every single-byte corruption of it.
//!
//! To accept a deliberate format change, bump `FORMAT_VERSION`, update `FORMAT.md`, and run
//! `REGT_BLESS=1 cargo test -p shared --test loopback` to rewrite `tests/golden/table_v1.bin`.

use shared::limits::{HEADER_LEN, MAX_TABLE_LEN};
use shared::{
    decode, DecodeError, Direction, GaitTable, JointDescriptor, Provenance, SampleBlock, Segment,
    ServoModel, FORMAT_VERSION,
};

const GOLDEN_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/table_v1.bin");

fn le(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

struct Blocks {
    stride: Vec<u8>,
    start: Vec<u8>,
    stop: Vec<u8>,
}

/// Three joints, a 4-sample stride, a 2-sample start and a 3-sample stop segment: small enough
/// to corrupt exhaustively, with every optional field present.
fn blocks() -> Blocks {
    Blocks {
        stride: le(&[
            0.0, 0.25, -0.5, 0.125, 0.5, -0.25, 0.0, -0.25, 0.5, -0.125, -0.5, 0.25,
        ]),
        start: le(&[0.0, 0.0, 0.0, 0.0, 0.125, -0.25]),
        stop: le(&[0.0, 0.125, -0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    }
}

fn golden_table(b: &Blocks) -> GaitTable<'_> {
    // Each joint is what its servo model can be (`JointDescriptor::check`): the model's
    // resolution within 1 % (195.5 and 652.0 are exact in f32), a zero offset inside its tick
    // range, a velocity limit below every model's no-load speed.
    let joint =
        |name, servo_id, servo_model, zero_offset, direction, ticks_per_rad| JointDescriptor {
            name,
            servo_id,
            servo_model,
            zero_offset,
            direction,
            ticks_per_rad,
            min_angle: -1.0,
            max_angle: 1.0,
            max_velocity: 4.5,
        };
    GaitTable {
        robot: "RE",
        joints: heapless::Vec::from_slice(&[
            joint(
                "l_hip",
                1,
                ServoModel::Ax12a,
                512,
                Direction::Positive,
                195.5,
            ),
            joint(
                "l_knee",
                2,
                ServoModel::Mx28,
                2048,
                Direction::Negative,
                652.0,
            ),
            joint(
                "l_ank",
                3,
                ServoModel::Xm430W350,
                1000,
                Direction::Positive,
                652.0,
            ),
        ])
        .unwrap(),
        stride: Segment {
            duration_us: 1_600_000,
            samples: SampleBlock::new(&b.stride, 3).unwrap(),
        },
        start: Some(Segment {
            duration_us: 400_000,
            samples: SampleBlock::new(&b.start, 3).unwrap(),
        }),
        stop: Some(Segment {
            duration_us: 600_000,
            samples: SampleBlock::new(&b.stop, 3).unwrap(),
        }),
        key_poses: heapless::Vec::from_slice(&[0, 2, 3]).unwrap(),
        provenance: Provenance {
            algorithm: "eda_s_q",
            seed: 300,
            upsilon: 2.5,
            learner_version: "0.1.0",
        },
    }
}

fn encode(t: &GaitTable<'_>) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_TABLE_LEN];
    let n = t.encode(&mut buf).expect("the golden table is valid");
    buf.truncate(n);
    buf
}

fn golden_bytes() -> Vec<u8> {
    encode(&golden_table(&blocks()))
}

/// The body written out by hand from `FORMAT.md`: postcard varints, zigzag for `i32`, `f32`/`f64`
/// little endian, strings and byte blocks as varint length + bytes, options as a 0/1 tag.
fn body_by_hand() -> Vec<u8> {
    let b = blocks();
    let mut v = Vec::new();
    let s = |v: &mut Vec<u8>, s: &str| {
        v.push(s.len() as u8);
        v.extend_from_slice(s.as_bytes());
    };
    s(&mut v, "RE");
    v.push(3); // joint count
    let joint =
        |v: &mut Vec<u8>, name: &str, id: u8, model: &[u8], zero: &[u8], dir: u8, tpr: f32| {
            s(v, name);
            v.push(id);
            v.extend_from_slice(model);
            v.extend_from_slice(zero);
            v.push(dir);
            for x in [tpr, -1.0, 1.0, 4.5] {
                v.extend_from_slice(&x.to_le_bytes());
            }
        };
    // Model numbers 12, 29, 1020 as varints; zero offsets 512, 2048, 1000 zigzagged (1024,
    // 4096, 2000 = 0x7d0).
    joint(&mut v, "l_hip", 1, &[12], &[0x80, 0x08], 0, 195.5);
    joint(&mut v, "l_knee", 2, &[29], &[0x80, 0x20], 1, 652.0);
    joint(&mut v, "l_ank", 3, &[0xfc, 0x07], &[0xd0, 0x0f], 0, 652.0);
    // Stride: 1_600_000 µs = 0x186a00 as varint, then 48 bytes of samples.
    v.extend_from_slice(&[0x80, 0xd4, 0x61, 48]);
    v.extend_from_slice(&b.stride);
    // Start (Some): 400_000 µs = 0x61a80, 24 bytes.
    v.extend_from_slice(&[1, 0x80, 0xb5, 0x18, 24]);
    v.extend_from_slice(&b.start);
    // Stop (Some): 600_000 µs = 0x927c0, 36 bytes.
    v.extend_from_slice(&[1, 0xc0, 0xcf, 0x24, 36]);
    v.extend_from_slice(&b.stop);
    v.extend_from_slice(&[3, 0, 2, 3]); // key poses
    s(&mut v, "eda_s_q");
    v.extend_from_slice(&[0xac, 0x02]); // seed 300
    v.extend_from_slice(&2.5f64.to_le_bytes());
    s(&mut v, "0.1.0");
    v
}

#[test]
fn golden_layout_matches_the_format_document() {
    let bytes = golden_bytes();
    let body = body_by_hand();
    let mut expected = Vec::new();
    expected.extend_from_slice(b"REGT");
    expected.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    expected.extend_from_slice(&(body.len() as u32).to_le_bytes());
    expected.extend_from_slice(&body);
    let crc = crc_by_hand(&expected);
    expected.extend_from_slice(&crc.to_le_bytes());
    assert_eq!(bytes, expected);
}

/// Bitwise CRC-32 (reflected 0xEDB88320, init and xor-out 0xFFFFFFFF), independent of `crc`.
fn crc_by_hand(data: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &byte in data {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn crc_matches_the_check_value_of_crc32() {
    // The standard check value of CRC-32/ISO-HDLC for "123456789".
    assert_eq!(crc_by_hand(b"123456789"), 0xcbf4_3926);
    assert_eq!(shared::crc32(b"123456789"), 0xcbf4_3926);
}

#[test]
fn golden_file_is_what_this_build_writes() {
    let bytes = golden_bytes();
    if std::env::var_os("REGT_BLESS").is_some() {
        std::fs::write(GOLDEN_PATH, &bytes).unwrap();
    }
    let committed = std::fs::read(GOLDEN_PATH).expect("golden table is committed");
    assert_eq!(
        committed, bytes,
        "the encoding changed: bump FORMAT_VERSION, update FORMAT.md and re-bless (see module doc)"
    );
}

#[test]
fn golden_table_round_trips_with_every_field() {
    let b = blocks();
    let table = golden_table(&b);
    let committed = std::fs::read(GOLDEN_PATH).unwrap();
    let decoded = decode(&committed).unwrap();
    assert_eq!(decoded, table);
    assert_eq!(decoded.stride.samples.get(2, 1), -0.25);
    assert_eq!(decoded.stop.unwrap().sample_count(), 3);
    // The sample block is a view into the input, not a copy.
    let at = decoded.stride.samples.as_bytes().as_ptr() as usize - committed.as_ptr() as usize;
    assert!(at > HEADER_LEN && at < committed.len());
}

#[test]
fn every_truncation_is_rejected_as_truncated() {
    let bytes = golden_bytes();
    for len in 0..bytes.len() {
        match decode(&bytes[..len]) {
            Err(DecodeError::Truncated { available, needed }) => {
                assert_eq!(available, len);
                assert!(needed > len);
            }
            other => panic!("prefix of {len} bytes: {other:?}"),
        }
    }
}

#[test]
fn every_single_byte_corruption_is_rejected_with_the_right_error() {
    let bytes = golden_bytes();
    let mut corrupted = bytes.clone();
    for at in 0..bytes.len() {
        for flip in 1..=255u8 {
            corrupted[at] = bytes[at] ^ flip;
            let result = decode(&corrupted);
            let right = match at {
                0..4 => matches!(result, Err(DecodeError::BadMagic { .. })),
                4..6 => matches!(result, Err(DecodeError::UnsupportedVersion { .. })),
                6..HEADER_LEN => matches!(
                    result,
                    Err(DecodeError::Truncated { .. }
                        | DecodeError::TrailingBytes { .. }
                        | DecodeError::Oversized { .. })
                ),
                _ => matches!(result, Err(DecodeError::CrcMismatch { .. })),
            };
            assert!(right, "byte {at} ^ {flip:#04x}: {result:?}");
        }
        corrupted[at] = bytes[at];
    }
}

#[test]
fn trailing_bytes_are_rejected() {
    let mut bytes = golden_bytes();
    let expected = bytes.len();
    bytes.push(0);
    assert_eq!(
        decode(&bytes),
        Err(DecodeError::TrailingBytes {
            expected,
            found: expected + 1
        })
    );
}

/// Sizes quoted in FORMAT.md: the learner's default table (240 samples per step: a 480-sample
/// stride, a 360-sample start and a 361-sample stop segment) for the 10-joint model and for all
/// 23 servos of RE, with realistic names.
#[test]
fn table_sizes_for_the_default_and_the_full_robot() {
    let size = |joints: usize, stride: usize, start: usize, stop: usize| {
        let names: Vec<String> = (0..joints).map(|j| format!("joint_name_{j:02}")).collect();
        let stride = vec![0u8; joints * stride * 4];
        let start = vec![0u8; joints * start * 4];
        let stop = vec![0u8; joints * stop * 4];
        let b = blocks();
        let mut t = golden_table(&b);
        t.joints.clear();
        for (j, n) in names.iter().enumerate() {
            let mut d = t_joint();
            d.name = n;
            d.servo_id = j as u8 + 1;
            t.joints.push(d).unwrap();
        }
        t.stride = Segment {
            duration_us: 1_600_000,
            samples: SampleBlock::new(&stride, joints).unwrap(),
        };
        t.start = Some(Segment {
            duration_us: 1_200_000,
            samples: SampleBlock::new(&start, joints).unwrap(),
        });
        t.stop = Some(Segment {
            duration_us: 1_200_000,
            samples: SampleBlock::new(&stop, joints).unwrap(),
        });
        let n = encode(&t).len();
        assert_eq!(n, t.encoded_len());
        assert!(n <= MAX_TABLE_LEN);
        n
    };
    let samples = 480 + 360 + 361;
    let default_robot = size(10, 480, 360, 361);
    let full_robot = size(23, 480, 360, 361);
    println!(
        "table bytes ({samples} samples): 10 joints = {default_robot}, 23 joints = {full_robot}"
    );
    // Samples dominate: 4 bytes per joint-sample, plus a bounded per-joint and fixed overhead.
    assert!(default_robot > 4 * 10 * samples && default_robot < 4 * 10 * samples + 10 * 60 + 100);
    assert!(full_robot > 4 * 23 * samples && full_robot < 4 * 23 * samples + 23 * 60 + 100);
}

fn t_joint() -> JointDescriptor<'static> {
    JointDescriptor {
        name: "",
        servo_id: 0,
        servo_model: ServoModel::Ax12a,
        zero_offset: 512,
        direction: Direction::Positive,
        ticks_per_rad: 195.5,
        min_angle: -1.0,
        max_angle: 1.0,
        max_velocity: 6.0,
    }
}
