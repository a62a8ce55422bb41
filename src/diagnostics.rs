//! The GPU time spans our passes record (Bevy's `RenderDiagnosticsPlugin` turns them
//! into `DiagnosticsStore` paths `render/<span>/elapsed_gpu`).

use bevy::diagnostic::DiagnosticsStore;
use bevy::platform::time::Instant;

/// Our passes' spans, in the order they run (`NprSystems`; a view records those of the
/// passes it runs).
pub const NPR_SPANS: [&str; 10] = [
    "npr/gbuffer",
    "npr/ssao",
    "npr/temporal",
    "npr/blur",
    "npr/material_ao",
    "npr/material_ao_clear",
    "npr/composite",
    "npr/entity_mask",
    "npr/outline",
    "npr/entity_lines",
];

/// The render time span a `DiagnosticsStore` path measures on the GPU:
/// `render/<span>/elapsed_gpu` gives `<span>` (e.g. `npr/ssao`).
pub fn gpu_span(path: &str) -> Option<&str> {
    path.strip_prefix("render/")?.strip_suffix("/elapsed_gpu")
}

/// Our passes' GPU times (smoothed, in ms) as of the latest frame whose timings have
/// arrived, in the order the passes run: a pass that did not run in that frame is left
/// out. `DiagnosticsStore` keeps a pass's last values after it stops running (a stage a
/// camera turned off, a pass that ran only in the first frames), so listing every
/// `npr/` diagnostic would show what no longer costs anything. Bevy's
/// `RenderDiagnosticsPlugin` stamps every span of a frame with one instant, so the
/// latest frame's are those with the newest.
pub fn current_npr_spans(store: &DiagnosticsStore) -> Vec<(&str, f64)> {
    let measured: Vec<(&str, f64, Instant)> = store
        .iter()
        .filter_map(|diagnostic| {
            let span = gpu_span(diagnostic.path().as_str())?;
            let time = diagnostic.measurement()?.time;
            Some((span, diagnostic.smoothed()?, time))
        })
        .collect();
    // Of every render span (Bevy's too): one that ran decides which frame is the latest.
    let Some(latest) = measured.iter().map(|&(.., time)| time).max() else {
        return Vec::new();
    };
    let mut spans: Vec<(&str, f64)> = measured
        .into_iter()
        .filter(|&(span, _, time)| time == latest && span.starts_with("npr/"))
        .map(|(span, ms, _)| (span, ms))
        .collect();
    spans.sort_by_key(|(span, _)| {
        NPR_SPANS
            .iter()
            .position(|s| s == span)
            .unwrap_or(NPR_SPANS.len())
    });
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every span a pass of the crate records is listed: the sources are read for
    /// `time_span(.., "npr/..")` calls.
    #[test]
    fn every_recorded_span_is_listed() {
        let mut recorded = Vec::new();
        for (_, file) in &crate::crate_sources("rs") {
            for part in file.split("time_span(").skip(1) {
                let label = part.split('"').nth(1).filter(|l| {
                    l.strip_prefix("npr/").is_some_and(|name| {
                        name.chars().all(|c| c.is_ascii_lowercase() || c == '_')
                    })
                });
                if let Some(label) = label {
                    recorded.push(label.to_string());
                }
            }
        }
        assert!(recorded.len() >= NPR_SPANS.len(), "found {recorded:?}");
        for label in &recorded {
            assert!(
                NPR_SPANS.contains(&label.as_str()),
                "{label} is not in NPR_SPANS"
            );
        }
    }

    /// Of three passes measured in one frame and one that ran only in an earlier frame,
    /// the three, in pass order; none from an empty store.
    #[test]
    fn current_spans_leave_out_passes_that_stopped() {
        use bevy::diagnostic::{Diagnostic, DiagnosticMeasurement, DiagnosticPath};
        use std::time::Duration;
        let mut store = DiagnosticsStore::default();
        assert!(current_npr_spans(&store).is_empty());
        let earlier = Instant::now();
        let latest = earlier + Duration::from_millis(600);
        for (span, ms, time) in [
            ("npr/outline", 30.0, latest),
            ("npr/composite", 67.0, earlier),
            ("npr/ssao", 33.0, latest),
            ("main_opaque_pass_3d", 250.0, latest),
        ] {
            let path = DiagnosticPath::new(format!("render/{span}/elapsed_gpu"));
            let mut diagnostic = Diagnostic::new(path);
            diagnostic.add_measurement(DiagnosticMeasurement { time, value: ms });
            store.add(diagnostic);
        }
        assert_eq!(
            current_npr_spans(&store),
            [("npr/ssao", 33.0), ("npr/outline", 30.0)]
        );
    }

    #[test]
    fn spans_from_paths() {
        assert_eq!(gpu_span("render/npr/ssao/elapsed_gpu"), Some("npr/ssao"));
        assert_eq!(gpu_span("render/npr/ssao/elapsed_cpu"), None);
        assert_eq!(gpu_span("frame_time"), None);
    }
}
