//! The model loader on arbitrary bytes: it must return `Ok` or a located `Err`, never panic,
//! and its diagnostics must render.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match fcm_model::parse_model(text, "fuzz.toml") {
        Ok(model) => {
            for w in &model.warnings {
                let _ = fcm_model::render_warning(w);
            }
        }
        Err(e) => {
            // A located error points into the text it came from.
            if let Some(span) = &e.span {
                assert!(span.start <= text.len() && span.end <= text.len(), "{e:?}");
            }
            let rendered = fcm_model::render_error(&e);
            assert!(rendered.contains("error"), "{rendered}");
        }
    }
});
