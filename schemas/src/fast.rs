//! Hand-written protobuf encoder for [`proto::Frame`], the one message written per
//! iteration. Produces exactly prost's bytes (tested), in one pass over each column instead
//! of prost's length pass plus write pass.

use crate::proto;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn scalar(out: &mut Vec<u8>, field: u32, v: u64) {
    if v != 0 {
        varint(out, u64::from(field << 3));
        varint(out, v);
    }
}

fn packed<T: Copy>(
    out: &mut Vec<u8>,
    scratch: &mut Vec<u8>,
    field: u32,
    values: &[T],
    as_u64: impl Fn(T) -> u64,
) {
    if values.is_empty() {
        return;
    }
    scratch.clear();
    for &v in values {
        varint(scratch, as_u64(v));
    }
    varint(out, u64::from((field << 3) | 2));
    varint(out, scratch.len() as u64);
    out.extend_from_slice(scratch);
}

/// Appends the protobuf encoding of `f` to `out` (`scratch` is reused working space).
pub fn encode_frame(f: &proto::Frame, out: &mut Vec<u8>, scratch: &mut Vec<u8>) {
    scalar(out, 1, u64::from(f.generation));
    scalar(out, 2, u64::from(f.epoch));
    scalar(out, 3, u64::from(f.test));
    scalar(out, 4, u64::from(f.iteration));
    packed(out, scratch, 5, &f.x_voxels, u64::from);
    packed(out, scratch, 6, &f.y_voxels, u64::from);
    packed(out, scratch, 7, &f.z_voxels, u64::from);
    // Enums encode as int32: negative values sign-extend to 64 bits.
    packed(out, scratch, 8, &f.activity, |v: i32| i64::from(v) as u64);
    packed(out, scratch, 9, &f.energy_deciunits, u64::from);
    packed(out, scratch, 10, &f.fov_voxels, u64::from);
    scalar(out, 11, u64::from(f.rrvg));
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn matches_prost_bytes() {
        let frames = [
            proto::Frame::default(),
            proto::Frame {
                generation: 3,
                epoch: 300,
                test: true,
                iteration: 1_000_000,
                x_voxels: vec![0, 1, 127, 128, 199, 16_384, u32::MAX],
                y_voxels: vec![5; 100],
                z_voxels: vec![],
                activity: vec![0, 1, 2, 3, 4, 5, -1],
                energy_deciunits: vec![10_000, 0, 4999],
                fov_voxels: vec![1, 9, 25, 49],
                rrvg: 4321,
            },
        ];
        let mut scratch = Vec::new();
        for f in &frames {
            let mut ours = Vec::new();
            encode_frame(f, &mut ours, &mut scratch);
            assert_eq!(ours, f.encode_to_vec());
            assert_eq!(proto::Frame::decode(ours.as_slice()).unwrap(), *f);
        }
    }
}
