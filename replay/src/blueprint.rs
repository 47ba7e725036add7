//! The default layout: the 3D swarm beside the time series and the event log.

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};

use crate::scene::paths;

/// The default blueprint; `evolution` adds the per-generation composition and performance.
#[must_use]
pub fn default_blueprint(evolution: bool) -> Blueprint {
    let mut series: Vec<ContainerLike> = vec![
        TimeSeriesView::new("RRVG (cumulative)")
            .with_origin(format!("/{}", paths::RRVG))
            .into(),
        TimeSeriesView::new("energy (units)")
            .with_origin(format!("/{}", paths::ENERGY))
            .into(),
        Tabs::new([
            TimeSeriesView::new("share of agents by activity")
                .with_origin(format!("/{}", paths::ACTIVITY))
                .into(),
            TimeSeriesView::new("roles so far (share of active agents)")
                .with_origin(format!("/{}", paths::ROLES))
                .into(),
        ])
        .into(),
    ];
    // Per-generation series live on the `generation` timeline; they sit behind the event
    // log so that the default `iteration` timeline shows no empty view.
    let mut tabs: Vec<ContainerLike> = vec![
        TextLogView::new("events")
            .with_origin(format!("/{}", paths::EVENTS))
            .into(),
        TextDocumentView::new("run")
            .with_origin(format!("/{}", paths::RUN))
            .into(),
    ];
    if evolution {
        tabs.push(
            TimeSeriesView::new("team by role per generation (timeline: generation)")
                .with_origin(format!("/{}", paths::COMPOSITION))
                .into(),
        );
        tabs.push(
            TimeSeriesView::new("RRVG and fitness per generation (timeline: generation)")
                .with_origin(format!("/{}", paths::EVOLUTION))
                .into(),
        );
    }
    series.push(Tabs::new(tabs).into());
    Blueprint::new(
        Horizontal::new([
            // Without the world's bounds: the viewer frames its eye on what the view holds,
            // and the 200^3 wireframe made it frame a mostly empty volume with the base small
            // in a corner. The base, the rocks and the swarm set the frame instead.
            Spatial3DView::new("swarm")
                .with_origin(format!("/{}", paths::WORLD))
                .with_contents(["$origin/**".to_owned(), format!("- /{}", paths::BOUNDS)])
                .into(),
            Vertical::new(series).into(),
        ])
        .with_column_shares([0.6, 0.4]),
    )
    // Evolution runs also have `generation` and `epoch` timelines; open on iterations.
    .with_time_panel(TimePanel::new().with_timeline(crate::scene::TIMELINE_ITERATION))
}
