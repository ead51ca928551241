use std::process::ExitCode;

fn main() -> ExitCode {
    // Mesa's Vulkan drivers probe Wayland whenever wgpu enumerates adapters and print an
    // error each time XDG_RUNTIME_DIR is unset (headless machines); a temp dir quiets them.
    // Set here, before any thread starts.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    vislab::malloc_policy::keep_freed_memory();
    vislab::cli::main()
}
