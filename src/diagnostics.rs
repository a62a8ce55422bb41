//! The GPU time spans our passes record (Bevy's `RenderDiagnosticsPlugin` turns them
//! into `DiagnosticsStore` paths `render/<span>/elapsed_gpu`).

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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every span a pass of the crate records is listed: the sources are read for
    /// `time_span(.., "npr/..")` calls.
    #[test]
    fn every_recorded_span_is_listed() {
        fn sources(dir: &std::path::Path, out: &mut Vec<String>) {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    sources(&path, out);
                } else if path.extension().is_some_and(|e| e == "rs") {
                    out.push(std::fs::read_to_string(path).unwrap());
                }
            }
        }
        let mut files = Vec::new();
        sources(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut files,
        );
        let mut recorded = Vec::new();
        for file in &files {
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

    #[test]
    fn spans_from_paths() {
        assert_eq!(gpu_span("render/npr/ssao/elapsed_gpu"), Some("npr/ssao"));
        assert_eq!(gpu_span("render/npr/ssao/elapsed_cpu"), None);
        assert_eq!(gpu_span("frame_time"), None);
    }
}
