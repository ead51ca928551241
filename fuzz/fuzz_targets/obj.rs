//! OBJ checking and loading never panic on any bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if vislab::obj::validate(data, "fuzz.obj").is_ok() {
        let dir = std::env::temp_dir().join(format!("vislab-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("input.obj");
        if std::fs::write(&path, data).is_ok() {
            let _ = vislab::obj::load(&path);
        }
    }
});
