//! Tests of the scene built from recorded messages: entities, colours and timelines.

use super::*;

/// Values the validation step would leave out, fed to the scene directly: its own
/// arithmetic must hold (a debug build panics on overflow).
#[test]
fn values_past_the_world_do_not_overflow_the_scene() {
    let rec = RecordingStream::disabled();
    let run = proto::RunInfo {
        agent_count: u32::MAX,
        ..Default::default()
    };
    let world = proto::World {
        size_voxels: u32::MAX,
        valued_rock_cells: vec![0, 7, u32::MAX],
        lander_x_voxels: u32::MAX,
        ..Default::default()
    };
    let mut scene = Scene::new(&rec, &run, &world, None, 0, SceneOptions::default()).unwrap();
    scene.push_event(proto::Event {
        kind: proto::EventKind::Delivery as i32,
        agent: u32::MAX,
        rock_x_voxels: u32::MAX,
        rock_y_voxels: u32::MAX,
        evaluator: u32::MAX,
        relays: vec![u32::MAX],
        ..Default::default()
    });
    scene
        .push_frame(&proto::Frame {
            iteration: u32::MAX,
            x_voxels: vec![u32::MAX; 3],
            y_voxels: vec![u32::MAX; 3],
            z_voxels: vec![u32::MAX; 2],
            activity: vec![-1, 6, i32::MAX],
            fov_voxels: vec![u32::MAX],
            energy_deciunits: vec![u32::MAX; 5],
            rrvg: u32::MAX,
            ..Default::default()
        })
        .unwrap();
    // The header's agent count sized nothing: the frame's two complete agents are drawn.
    assert_eq!(scene.positions.len(), 2);
    assert_eq!(scene.labels_logged, 2);
    let logged = scene.finish().unwrap();
    assert_eq!((logged.frames, logged.events, logged.links), (1, 1, 1));
}
