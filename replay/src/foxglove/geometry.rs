//! Foxglove's geometry for the scene: colours, poses, cubes, the clock and entities.

use foxglove::schemas::{Color, CubePrimitive, Pose, Quaternion, SceneEntity, Timestamp, Vector3};

use super::{NANOS_PER_ITERATION, frames};

/// Side of the explorers' spheres, in voxels (the rerun replay's radius, 2.2).
pub(super) const AGENT_SIZE_VOXELS: f64 = 4.4;
/// Height at which rocks are drawn, just above the base.
pub(super) const ROCK_Z_VOXELS: f32 = 0.2;
/// Bytes per rock in a cloud: x, y, z (float32) and red, green, blue, alpha (uint8), the
/// fields from which Foxglove colours a `foxglove.PointCloud` by itself.
pub(super) const ROCK_STRIDE_BYTES: u32 = 16;

pub(super) fn color(rgb: [u8; 3], alpha: f64) -> Color {
    Color {
        r: f64::from(rgb[0]) / 255.0,
        g: f64::from(rgb[1]) / 255.0,
        b: f64::from(rgb[2]) / 255.0,
        a: alpha,
    }
}

pub(super) fn at(p: [f32; 3]) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: f64::from(p[0]),
            y: f64::from(p[1]),
            z: f64::from(p[2]),
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

pub(super) fn cube(p: [f32; 3], size: [f64; 3], rgb: [u8; 3], alpha: f64) -> CubePrimitive {
    CubePrimitive {
        pose: Some(at(p)),
        size: Some(Vector3 {
            x: size[0],
            y: size[1],
            z: size[2],
        }),
        color: Some(color(rgb, alpha)),
    }
}

pub(super) fn time_of(iteration: u32) -> (u64, Timestamp) {
    (
        u64::from(iteration) * NANOS_PER_ITERATION,
        Timestamp::new(iteration, 0),
    )
}

pub(super) fn entity(id: &str, stamp: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: frames::WORLD.to_owned(),
        id: id.to_owned(),
        ..SceneEntity::default()
    }
}
