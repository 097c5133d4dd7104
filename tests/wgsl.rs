//! Every WGSL module dermis compiles is parsed and validated by naga on the CPU, exactly as the
//! renderer builds it (with common.wgsl in front where a pass includes it), and every .wgsl file
//! under src/ is part of some module.

use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn every_shader_module_parses_and_validates() {
    let mut failures = Vec::new();
    for (name, source) in dermis::render::SHADERS {
        match naga::front::wgsl::parse_str(source) {
            Err(e) => failures.push(format!(
                "{name}: parse error:\n{}",
                e.emit_to_string(source)
            )),
            Ok(module) => {
                let mut v = Validator::new(ValidationFlags::all(), Capabilities::all());
                if let Err(e) = v.validate(&module) {
                    failures.push(format!(
                        "{name}: validation error:\n{}",
                        e.emit_to_string(source)
                    ));
                }
                assert!(!module.entry_points.is_empty(), "{name} has no entry point");
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn every_wgsl_file_is_compiled_by_some_pass() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut stack = vec![dir];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "wgsl") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 6, "found only {files:?}");
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            dermis::render::SHADERS
                .iter()
                .any(|(_, s)| s.contains(text.trim())),
            "{} is not part of any module in dermis::render::SHADERS",
            f.display()
        );
    }
}
