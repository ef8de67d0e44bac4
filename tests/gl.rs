//! The GL backend (Mesa's llvmpipe through EGL, what a machine without Vulkan renders on), in a
//! test binary of its own: `WGPU_BACKEND=gl` is set for the whole process before any adapter is
//! asked for. Where GL is not there the test says plainly that it did not run (under `CI`, where
//! Mesa's EGL is installed, it fails).

use pathreel::Scenario;
use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
use pathreel::run::run_all;

/// GL copies no depth texture: its frames start from the backdrop's colour and draw the map
/// panels' world again to depth alone. The very pixels of drawing that world in full.
#[test]
fn on_gl_the_backdrop_changes_no_pixel() {
    // SAFETY: the only test in this binary, run before it starts any thread that reads the
    // environment.
    unsafe { std::env::set_var("WGPU_BACKEND", "gl") };
    let scenario = Scenario::article().unwrap();
    let comparison = Comparison::new(run_all(&scenario, &scenario.runs[..2]).unwrap()).unwrap();
    let options = |backdrop| RenderOptions {
        width: 480,
        height: 160,
        backdrop,
        ..RenderOptions::default()
    };
    let mut with = match ComparisonRenderer::new(&comparison, options(true)) {
        Ok(renderer) if renderer.adapter_info().backend == wgpu::Backend::Gl => renderer,
        other => {
            let why = match other {
                Ok(r) => format!("the adapter is {:?}, not GL", r.adapter_info().backend),
                Err(e) => e.to_string(),
            };
            assert!(
                std::env::var_os("CI").is_none(),
                "no GL adapter, and CI is set: this test must run there ({why})"
            );
            eprintln!("note: on_gl_the_backdrop_changes_no_pixel did not run: {why}");
            return;
        }
    };
    let mut without = ComparisonRenderer::new(&comparison, options(false)).unwrap();
    assert!(with.uses_backdrop() && !without.uses_backdrop());
    for t in [0.0, 22.0, 40.0, 80.0] {
        assert!(
            with.render(t).unwrap() == without.render(t).unwrap(),
            "t = {t} s"
        );
    }
}
