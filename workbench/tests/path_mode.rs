//! View > lighting once the view rests (issue 22): the path-traced passes are a choice for the
//! session, off by default, and the film converges under them.

mod common;

use std::time::Duration;

use common::{click, harness, idle, small};
use renderer::integrator::Integrator;
use workbench::gui::{Settings, Workbench};

#[test]
fn the_view_menu_switches_the_passes_to_path_tracing() {
    let mut h = harness(Workbench::new(Settings { samples_per_pixel: 2, ..small() }, None));
    idle(&mut h);
    h.run_steps(2);
    assert_eq!(h.state().settings.integrator, Integrator::Direct, "the interactive default");
    click(&mut h, "View");
    click(&mut h, "path traced");
    assert_eq!(h.state().settings.integrator, Integrator::Path);
    assert_eq!(h.state().session_settings().integrator, Integrator::Path);
    let session = h.state().session.as_ref().expect("a session");
    let generation = session.generation();
    let v = session
        .wait_for(Duration::from_secs(120), |f| f.generation == generation && f.converged)
        .expect("the path-traced frame converges");
    assert_eq!(v.samples_per_pixel, 2);
    assert!(v.pixels.iter().any(|p| p.max_element() > 0.05), "the teapot is lit");
    // And back: the direct mode again.
    click(&mut h, "direct");
    assert_eq!(h.state().session_settings().integrator, Integrator::Direct);
}
