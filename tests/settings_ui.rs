//! The settings panels are functions of the settings they edit: each is driven here on its own
//! struct, with no workbench and no GPU.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kiln::app::settings_ui::{bloom_ui, lighting_ui, post_ui, shafts_ui};
use kiln::scene::EnvironmentDesc;
use kiln::settings::{BloomSettings, PostSettings, RenderSettings, ShaftsSettings};

/// A harness over `state`, drawing `panel` and counting the frames it reported a change.
fn panel<S: 'static>(
    state: S,
    panel: impl Fn(&mut egui::Ui, &mut S) -> bool + 'static,
) -> Harness<'static, (S, usize)> {
    let mut h = Harness::new_ui_state(
        move |ui, (s, changes): &mut (S, usize)| {
            if panel(ui, s) {
                *changes += 1;
            }
        },
        (state, 0),
    );
    h.run();
    h
}

#[test]
fn bloom_panel_toggles_bloom_and_reports_the_change() {
    let mut h = panel(BloomSettings::DEFAULT, bloom_ui);
    assert_eq!(h.state().1, 0, "drawing alone changes nothing");
    h.get_by_label("enabled").click();
    h.run();
    assert!(h.state().0.enabled);
    assert_eq!(h.state().1, 1);
    assert_eq!(BloomSettings { enabled: false, ..h.state().0.clone() }, BloomSettings::DEFAULT, "only `enabled` moved");
}

#[test]
fn a_slider_edits_its_own_field_within_its_range() {
    let mut h = panel(BloomSettings::DEFAULT, bloom_ui);
    h.get_by_role_and_label(Role::Slider, "threshold").set_value_accesskit(2.5);
    h.run();
    assert_eq!(h.state().0.threshold, 2.5);
    assert!(h.state().1 >= 1);
    assert!(h.state().0.problems().is_empty());
}

#[test]
fn shafts_panel_edits_samples() {
    let mut h = panel(ShaftsSettings::DEFAULT, shafts_ui);
    h.get_by_role_and_label(Role::Slider, "samples").set_value_accesskit(128.0);
    h.run();
    assert_eq!(h.state().0.samples, 128);
    assert_eq!(ShaftsSettings { samples: 64, ..h.state().0.clone() }, ShaftsSettings::DEFAULT);
}

#[test]
fn post_panel_switches_to_the_ldr_path() {
    let mut h = panel(PostSettings::DEFAULT, post_ui);
    h.get_by_label("HDR (1)").click();
    h.run();
    assert!(!h.state().0.hdr);
    assert_eq!(h.state().0.bloom, BloomSettings::DEFAULT, "the post panel leaves the effects alone");
}

#[test]
fn lighting_panel_turns_msaa_on_as_four_samples() {
    let mut h = panel((RenderSettings::DEFAULT, EnvironmentDesc::default()), |ui, (r, e)| lighting_ui(ui, r, e));
    h.get_by_label("4× MSAA").click();
    h.run();
    assert_eq!(h.state().0.0.msaa, 4);
    assert!(h.state().0.0.problems().is_empty());
}

use kiln::app::settings_ui::{
    azimuth_elevation_from_direction, direction_from_azimuth_elevation, light_as_kind, light_ui,
};
use kiln::scene::{LightDesc, LightKind};

#[test]
fn the_light_panel_shows_the_keys_of_its_kind_only() {
    let cases = [
        (
            LightDesc::point([1.0, 2.0, 3.0]),
            &["position (m)", "range", "emitter radius"][..],
            &["azimuth", "outer cone", "angular diameter"][..],
        ),
        (
            LightDesc::spot([0.0, 2.0, 0.0], [0.0, -1.0, 0.0]),
            &["position (m)", "azimuth", "elevation", "inner cone", "outer cone"],
            &["angular diameter"],
        ),
        (
            LightDesc::directional([0.0, -1.0, 0.0]),
            &["azimuth", "elevation", "angular diameter", "emitter"],
            &["position (m)", "range", "emitter radius", "outer cone"],
        ),
    ];
    for (light, shown, hidden) in cases {
        let kind = light.kind;
        let h = panel(light, light_ui);
        for label in shown {
            assert!(h.query_all_by_label(label).next().is_some(), "{kind:?}: no `{label}`");
        }
        for label in hidden {
            assert!(h.query_all_by_label(label).next().is_none(), "{kind:?}: `{label}` shown");
        }
        assert_eq!(h.state().1, 0, "drawing alone changes nothing");
    }
}

#[test]
fn the_elevation_slider_turns_a_sun_and_keeps_it_valid() {
    let mut h = panel(LightDesc::directional([0.0, -1.0, 0.0]), light_ui);
    h.get_by_role_and_label(Role::Slider, "elevation").set_value_accesskit(30.0);
    h.run();
    let light = &h.state().0;
    let d = glam::Vec3::from(light.direction.unwrap());
    // 30° above the horizon, coming from +Z (azimuth 0): travelling toward −Z and down.
    assert!((d - glam::Vec3::new(0.0, -0.5, -(3f32.sqrt() / 2.0))).length() < 1e-5, "{d}");
    assert!(h.state().1 >= 1);
    let scene = kiln::scene::SceneDesc { lights: vec![light.clone()], ..Default::default() };
    assert!(scene.problems().is_empty(), "{:?}", scene.problems());
}

#[test]
fn azimuth_and_elevation_round_trip_a_direction() {
    for d in [[0.3, -1.0, 0.2], [-1.0, -0.1, 0.0], [0.0, -1.0, 0.0], [0.5, 0.5, -0.7]] {
        let d = glam::Vec3::from(d).normalize();
        let (a, e) = azimuth_elevation_from_direction(d);
        let back = direction_from_azimuth_elevation(a, e);
        assert!((back - d).length() < 1e-5, "{d} → ({a}, {e}) → {back}");
    }
}

#[test]
fn a_light_turned_into_another_kind_keeps_what_both_take_and_stays_valid() {
    let point =
        LightDesc { intensity: 7.0, range: Some(4.0), emitter: Some(true), ..LightDesc::point([2.0, 2.0, 2.0]) };
    for kind in LightKind::ALL {
        let turned = light_as_kind(&point, kind);
        assert_eq!((turned.kind, turned.intensity, turned.color), (kind, 7.0, point.color));
        let scene = kiln::scene::SceneDesc { lights: vec![turned.clone()], ..Default::default() };
        assert!(scene.problems().is_empty(), "{kind:?}: {:?}", scene.problems());
        if kind == LightKind::Spot {
            // Aimed from where it was toward the origin, and still ranged.
            let d = glam::Vec3::from(turned.direction.unwrap());
            assert!((d + glam::Vec3::splat(1.0).normalize()).length() < 1e-6, "{d}");
            assert_eq!((turned.position, turned.range), (point.position, point.range));
        }
        if kind == LightKind::Directional {
            assert_eq!((turned.position, turned.range, turned.emitter), (None, None, Some(true)));
        }
    }
}

#[test]
fn choosing_spot_in_the_kind_box_makes_the_light_a_valid_spot() {
    let mut h = panel(LightDesc::point([0.0, 3.0, 0.0]), light_ui);
    h.get_by_label("kind").click();
    h.run();
    h.get_by_label("spot").click();
    h.run();
    let light = &h.state().0;
    assert_eq!(light.kind, LightKind::Spot);
    assert_eq!(light.direction, Some([0.0, -1.0, 0.0]), "aimed at the origin below it");
    assert!(h.state().1 >= 1);
}
