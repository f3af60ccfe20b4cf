//! Capacity limits of the gait table, in one place. The player sizes its state from these, and
//! the decoder rejects any table that exceeds them.

/// Most joints a table may describe (RE has 23 servos; 32 leaves room).
pub const MAX_JOINTS: usize = 32;
/// Most samples in one segment (the stride, or a start or stop segment).
pub const MAX_SAMPLES: usize = 1024;
/// Fewest samples of the periodic stride (Catmull–Rom needs a ring of at least three).
pub const MIN_STRIDE_SAMPLES: usize = 3;
/// Most key-pose indices a table records.
pub const MAX_KEY_POSES: usize = 8;
/// Longest robot, joint, algorithm or version string, in bytes of UTF-8.
pub const MAX_NAME_LEN: usize = 32;
/// Highest servo id a table may use (Dynamixel ids 0–252; 253 and 254 are reserved/broadcast).
pub const MAX_SERVO_ID: u8 = 252;

/// Bytes of the fixed header: magic (4), format version (u16 LE), body length (u32 LE).
pub const HEADER_LEN: usize = 10;
/// Bytes of the CRC-32 trailer.
pub const CRC_LEN: usize = 4;

const fn varint_len(max: usize) -> usize {
    let mut n = 1;
    let mut v = max >> 7;
    while v > 0 {
        n += 1;
        v >>= 7;
    }
    n
}

const STR_MAX: usize = varint_len(MAX_NAME_LEN) + MAX_NAME_LEN;
/// name, servo id, servo model (u16 varint), zero offset (i32 zigzag varint), direction,
/// ticks/rad, min, max, velocity (f32 each).
const JOINT_MAX: usize = STR_MAX + 1 + 3 + 5 + 1 + 4 * 4;
const SEGMENT_MAX: usize =
    5 + varint_len(MAX_SAMPLES * MAX_JOINTS * 4) + MAX_SAMPLES * MAX_JOINTS * 4;

/// Largest body the decoder accepts: every field at its capacity.
pub const MAX_BODY_LEN: usize = STR_MAX
    + varint_len(MAX_JOINTS)
    + MAX_JOINTS * JOINT_MAX
    + SEGMENT_MAX
    + 2 * (1 + SEGMENT_MAX)
    + varint_len(MAX_KEY_POSES)
    + MAX_KEY_POSES * 3
    + STR_MAX
    + 10
    + 8
    + STR_MAX;

/// Largest encoded table, header and CRC included: a buffer this long always suffices.
pub const MAX_TABLE_LEN: usize = HEADER_LEN + MAX_BODY_LEN + CRC_LEN;
