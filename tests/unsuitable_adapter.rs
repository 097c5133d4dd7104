//! An adapter that cannot run the renderer is refused before any work starts, with the advice the
//! no-adapter case gives (issue 16): Mesa's OpenGL llvmpipe cannot render into the Rgba32Float
//! atlas, and used to fail minutes later deep inside renderer construction. Where this machine has
//! no OpenGL adapter at all (`WGPU_BACKEND=gl dermis adapters` lists none) the test says so and
//! checks nothing more; lavapipe's Debian packages bring one.

use std::process::Command;

fn dermis(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dermis"))
        .env("WGPU_BACKEND", "gl")
        .env("RUST_BACKTRACE", "0")
        .args(args)
        .output()
        .expect("the dermis binary runs")
}

#[test]
fn an_opengl_adapter_is_refused_up_front_with_what_to_install() {
    let listed = dermis(&["adapters"]);
    let list = String::from_utf8_lossy(&listed.stdout);
    if !listed.status.success() || !list.contains("Gl") {
        eprintln!("no OpenGL adapter on this machine; nothing to refuse:\n{list}");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gl.png");
    let o = dermis(&[
        "render",
        "--width",
        "64",
        "--height",
        "64",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "exit status {:?}:\n{err}",
        o.status
    );
    for needle in [
        "cannot run the renderer",
        "Rgba32Float",
        "mesa-vulkan-drivers",
    ] {
        assert!(
            err.contains(needle),
            "the message does not say '{needle}':\n{err}"
        );
    }
    assert!(
        !err.contains("panicked") && !err.contains("Validation"),
        "{err}"
    );
    assert!(!out.exists(), "{} was left behind", out.display());
}
