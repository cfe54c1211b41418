//! The BTF sample sphere under egui_kittest: scheme selection, neighbours and weights, values
//! at a sample pair equal to the stored one, ground truth beside them, dragging a direction.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use inspectors::Command;
use inspectors::btf_sphere::BtfSphere;
use renderer::material::btf::directions::angles;
use renderer::material::btf::{Btf, CompressSettings, MaterialKind, Role, Scheme, generate};

type State = (BtfSphere, Btf, Vec<Command>);

fn harness() -> Harness<'static, State> {
    let btf =
        generate(MaterialKind::Cloth, 2, &CompressSettings { clusters: 1, components: 4, iterations: 1, reassign: 1 });
    Harness::builder().with_size(egui::vec2(600.0, 1100.0)).build_ui_state(
        |ui, (view, btf, out): &mut State| {
            let cmds = view.ui(ui, btf);
            out.extend(cmds);
        },
        (BtfSphere::default(), btf, Vec::new()),
    )
}

#[test]
fn btf_sphere_shows_neighbours_values_and_ground_truth_per_scheme() {
    let mut h = harness();
    h.run();
    // Quadrilinear by default: between rings, four neighbours per direction.
    let (ti, to) = h.state().0.taps();
    assert_eq!((ti.len, to.len), (4, 4));
    h.get_by_role_and_label(egui::accesskit::Role::RadioButton, "barycentric").click();
    h.run();
    assert_eq!(h.state().0.scheme, Scheme::Barycentric);
    let (ti, _) = h.state().0.taps();
    assert_eq!(ti.len, 3);
    h.get_by_label("ground truth");
    // At a sample pair every scheme shows the stored value.
    let (_, t, p) = angles(20);
    let (_, t2, p2) = angles(45);
    h.state_mut().0.incident = (t, p);
    h.state_mut().0.outgoing = (t2, p2);
    h.run();
    let (view, btf, out) = h.state();
    let stored = btf.stored(0, 20, 45);
    for (s, v) in &view.values {
        assert!((*v - stored).abs().max_element() < 1e-5, "{s:?}: {v} vs {stored}");
    }
    // The ground truth is the micro-geometry rendered there: the stored value up to the
    // compression error.
    let truth = view.truth.expect("cloth names its source");
    assert!((truth - stored).abs().max_element() <= btf.stats.max_error + 1e-6);
    assert!(out.is_empty());
}

#[test]
fn the_survey_gives_every_schemes_cost_and_error_and_shades_with_the_chosen_one() {
    let mut h = harness();
    h.run();
    let survey = h.state().0.survey.as_ref().expect("a survey").1.clone();
    assert_eq!(survey.iter().map(|s| s.scheme).collect::<Vec<_>>(), Scheme::ALL);
    for s in &survey {
        assert!(s.ns.is_finite() && s.ns > 0.0, "{s:?}");
        // Cloth names its source: errors against the ground truth, of a sensible size.
        let rms = s.rms.expect("ground truth");
        assert!(rms > 0.0 && rms < 0.2, "{s:?}");
    }
    let rms = |k: Scheme| survey.iter().find(|s| s.scheme == k).and_then(|s| s.rms).unwrap_or(0.0);
    assert!(rms(Scheme::Quadrilinear) < rms(Scheme::Nearest), "{survey:?}");
    h.get_by_label("Shade with barycentric").click();
    h.run();
    assert_eq!(h.state().2, vec![Command::SetBtfScheme(Scheme::Barycentric)]);
}

#[test]
fn dragging_moves_the_nearest_direction() {
    let mut h = harness();
    h.run();
    let before = h.state().0.outgoing;
    let start = h.state().0.screen_of(h.state().0.incident).expect("disk");
    let target = h.state().0.screen_of((60f64.to_radians(), 90f64.to_radians())).expect("disk");
    h.hover_at(start);
    h.run();
    h.drag_at(start);
    h.run();
    for k in 1..=5 {
        h.hover_at(start + (target - start) * (k as f32 / 5.0));
        h.run();
    }
    h.drop_at(target);
    h.run();
    let (view, ..) = h.state();
    let (t, p) = view.incident;
    assert!((t.to_degrees() - 60.0).abs() < 1.0 && (p.to_degrees() - 90.0).abs() < 1.5, "{t} {p}");
    assert_eq!(view.outgoing, before, "only the grabbed direction moves");
    assert_eq!(view.dragging, None::<Role>);
}
