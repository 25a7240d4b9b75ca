//! The committed C header is the one cbindgen generates from `crates/control/src`: a change of
//! the C ABI without regenerating the header fails here. Regenerate with
//! `CONTACTROLL_UPDATE_HEADER=1 cargo test -p contactroll-control-ffi --test header`.

use std::path::PathBuf;

fn control_crate() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../control")
}

fn generated_header() -> String {
    let dir = control_crate();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut text = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses crates/control/src")
        .write(&mut text);
    String::from_utf8(text).expect("UTF-8 header")
}

#[test]
fn committed_header_is_the_generated_one() {
    let path = control_crate().join("include/contactroll_control.h");
    let generated = generated_header();
    if std::env::var_os("CONTACTROLL_UPDATE_HEADER").is_some() {
        // Atomic: a half-written header never stands.
        let tmp = path.with_extension("h.tmp");
        std::fs::write(&tmp, &generated).unwrap();
        std::fs::rename(&tmp, &path).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} differs from the header cbindgen generates from crates/control/src; regenerate it \
         with CONTACTROLL_UPDATE_HEADER=1 cargo test -p contactroll-control-ffi --test header",
        path.display()
    );
}
