//! The default layout: the 3D swarm beside the time series and the event log.

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView, TextLogView,
    TimeSeriesView, Vertical,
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
    if evolution {
        series.push(
            Tabs::new([
                TimeSeriesView::new("deployed team by role, per generation")
                    .with_origin(format!("/{}", paths::COMPOSITION))
                    .into(),
                TimeSeriesView::new("deployed RRVG and mean fitness, per generation")
                    .with_origin(format!("/{}", paths::EVOLUTION))
                    .into(),
            ])
            .into(),
        );
    }
    series.push(
        Tabs::new([
            TextLogView::new("events")
                .with_origin(format!("/{}", paths::EVENTS))
                .into(),
            TextDocumentView::new("run")
                .with_origin(format!("/{}", paths::RUN))
                .into(),
        ])
        .into(),
    );
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("swarm")
                .with_origin(format!("/{}", paths::WORLD))
                .into(),
            Vertical::new(series).into(),
        ])
        .with_column_shares([0.6, 0.4]),
    )
}
