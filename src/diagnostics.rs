//! The GPU time spans our passes record (Bevy's `RenderDiagnosticsPlugin` turns them
//! into `DiagnosticsStore` paths `render/<span>/elapsed_gpu`).

/// Our passes' spans, in the order they run.
pub const NPR_SPANS: [&str; 6] = [
    "npr/gbuffer",
    "npr/ssao",
    "npr/temporal",
    "npr/blur",
    "npr/composite",
    "npr/outline",
];

/// The render time span a `DiagnosticsStore` path measures on the GPU:
/// `render/<span>/elapsed_gpu` gives `<span>` (e.g. `npr/ssao`).
pub fn gpu_span(path: &str) -> Option<&str> {
    path.strip_prefix("render/")?.strip_suffix("/elapsed_gpu")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_from_paths() {
        assert_eq!(gpu_span("render/npr/ssao/elapsed_gpu"), Some("npr/ssao"));
        assert_eq!(gpu_span("render/npr/ssao/elapsed_cpu"), None);
        assert_eq!(gpu_span("frame_time"), None);
    }
}
