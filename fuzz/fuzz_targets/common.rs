//! Shared by the fuzz targets: every diagnostic must point inside its file and render.

use tmpnav_pddl::Diagnostics;

pub fn assert_valid(diags: &Diagnostics) {
    for d in diags {
        let len = d.file.text().len();
        assert!(d.span.start <= d.span.end && d.span.end <= len, "{d}");
        let pos = d.position();
        assert!(pos.line >= 1 && pos.column >= 1, "{d}");
        for label in &d.labels {
            assert!(label.span.end <= label.file.text().len(), "{d}");
        }
    }
    let _ = diags.render();
}
