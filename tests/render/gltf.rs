//! A real glTF scene (`assets/models/camp.glb`, made by `assets/make_camp.py`) through
//! Bevy's loader, toon-shaded by `ToonScene`: the counts of converted meshes and
//! materials, the fields that must survive, a second instance that converts nothing new
//! and a mesh added later.

use bevy::{camera::RenderTarget, mesh::skinning::SkinnedMesh, prelude::*, render::view::Msaa};
use bevy_npr_ssao::{
    headless::{AwaitedAssets, HeadlessRenderer},
    prelude::*,
    toon::{ToonConverted, ToonSceneCache},
};

use crate::common::*;

/// The file's materials: Grass, Bark, Leaves, Crate, Barrel, Stone, Glass, Flame,
/// Tunic and Skin.
const MATERIALS: usize = 10;
/// Its mesh primitives: the ground, three trunks, three crowns, two crates, the
/// barrel's side and lid, the rock, the lantern's glass and flame, and the character's
/// tunic and skin.
const PRIMITIVES: usize = 16;
/// The glass primitives (kept standard by name).
const GLASS: usize = 1;

fn camp_renderer() -> HeadlessRenderer {
    renderer_with(UVec2::new(128, 96), |plugins| {
        plugins.set(AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/assets").into(),
            ..default()
        })
    })
}

fn camp(world: &mut World) -> Entity {
    camp_with(world, ToonShading::default())
}

/// The camp's scene, loading or loaded.
fn camp_scene(world: &World) -> Handle<WorldAsset> {
    world
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset("models/camp.glb"))
}

/// A camera with `Ssao::high()` and `Outlines::default()` looking at the camp.
fn spawn_npr_camera(world: &mut World, target: Handle<Image>) {
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(0.6, 1.7, 4.6).looking_at(Vec3::new(0.0, 0.8, -0.6), Vec3::Y),
        Msaa::Off,
        Ssao::high(),
        Outlines::default(),
    ));
}

fn camp_with(world: &mut World, shading: ToonShading) -> Entity {
    let scene = camp_scene(world);
    world.insert_resource(AwaitedAssets(vec![scene.clone().untyped()]));
    world
        .spawn((
            WorldAssetRoot(scene),
            ToonScene::new(shading).with_material("Glass", ToonChoice::Standard),
        ))
        .id()
}

/// (meshes with a toon material, with a StandardMaterial, distinct toon materials)
fn census(world: &mut World) -> (usize, usize, usize) {
    let toon: Vec<AssetId<ToonMaterial>> = world
        .query::<&MeshMaterial3d<ToonMaterial>>()
        .iter(world)
        .map(|m| m.id())
        .collect();
    let standard = world
        .query::<&MeshMaterial3d<StandardMaterial>>()
        .iter(world)
        .count();
    let distinct: std::collections::HashSet<_> = toon.iter().collect();
    (toon.len(), standard, distinct.len())
}

#[test]
fn a_gltf_scene_is_toon_shaded_in_one_line() {
    let _gpu = gpu_lock();
    let mut renderer = camp_renderer();
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let first = camp(world);
    spawn_npr_camera(world, target);
    let frame = renderer.render().expect("the camp renders");
    frame.save_png(out_path("gltf_camp")).unwrap();
    assert!(take_warnings().is_empty());

    let world = renderer.app_mut().world_mut();
    let (toon, standard, distinct) = census(world);
    let conversions = world.resource::<ToonSceneCache>().conversions();
    println!(
        "one camp: {toon} toon meshes ({distinct} materials), {standard} standard, \
         {conversions} conversions"
    );
    assert_eq!(toon, PRIMITIVES - GLASS);
    assert_eq!(standard, GLASS);
    // One toon material per source material, the glass's excepted: the three trunks
    // share Bark, the crowns Leaves, the crates Crate, the barrel's side and lid Barrel.
    assert_eq!(distinct, MATERIALS - 1);
    assert_eq!(conversions, MATERIALS - 1);

    // The fields that make each material what it is came through the loader and the
    // conversion: the leaves' alpha mask, sides and texture, the flame's unlit and
    // emissive, the crate's texture; the character stays skinned.
    let materials = world.resource::<Assets<ToonMaterial>>();
    let bases: Vec<&StandardMaterial> = materials.iter().map(|(_, m)| &m.base).collect();
    assert!(bases.iter().any(|b| b.alpha_mode == AlphaMode::Mask(0.5)
        && b.double_sided
        && b.base_color_texture.is_some()));
    assert!(bases.iter().any(|b| b.unlit && b.emissive.red > 0.5));
    assert_eq!(
        bases
            .iter()
            .filter(|b| b.base_color_texture.is_some())
            .count(),
        6
    );
    let skinned_toon = world
        .query_filtered::<(), (With<SkinnedMesh>, With<MeshMaterial3d<ToonMaterial>>)>()
        .iter(world)
        .count();
    assert_eq!(skinned_toon, 2, "the character's two primitives");
    assert_eq!(
        world.query::<&ToonConverted>().iter(world).count(),
        PRIMITIVES - GLASS
    );

    // A second instance converts nothing new; a mesh added to the first later is
    // converted when it appears.
    camp(world);
    let late_source = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from_color(Color::srgb(0.9, 0.1, 0.1)));
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(0.3));
    let late = world
        .spawn((
            Mesh3d(cube),
            MeshMaterial3d(late_source),
            Transform::from_xyz(-0.5, 0.15, 1.0),
            ChildOf(first),
        ))
        .id();
    renderer.render().expect("two camps render");
    let world = renderer.app_mut().world_mut();
    let (toon, standard, distinct) = census(world);
    let conversions = world.resource::<ToonSceneCache>().conversions();
    println!(
        "two camps and a cube: {toon} toon meshes ({distinct} materials), {conversions} conversions"
    );
    assert_eq!(toon, 2 * (PRIMITIVES - GLASS) + 1);
    assert_eq!(standard, 2 * GLASS);
    assert_eq!(distinct, MATERIALS);
    assert_eq!(conversions, MATERIALS);
    assert!(world.get::<MeshMaterial3d<ToonMaterial>>(late).is_some());
}

/// A warning about a toon material names it as its user knows it: a scene's converted
/// material by the glTF material it came from (`models/camp.glb#Material0`), one made
/// in code as `ToonMaterial` and its index, never by the whole generic type.
#[test]
fn warnings_name_toon_materials_as_their_user_knows_them() {
    let _gpu = gpu_lock();
    let mut renderer = camp_renderer();
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let _ = take_warnings();
    camp_with(
        world,
        ToonShading {
            bands: 0,
            ..default()
        },
    );
    let handmade = world
        .resource_mut::<Assets<ToonMaterial>>()
        .add(ToonMaterial {
            base: StandardMaterial::default(),
            extension: ToonShading {
                bands: 0,
                ..default()
            },
        });
    let cube = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::from_length(0.3));
    world.spawn((Mesh3d(cube), MeshMaterial3d(handmade)));
    world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        Transform::from_xyz(0.6, 1.7, 4.6).looking_at(Vec3::new(0.0, 0.8, -0.6), Vec3::Y),
    ));
    renderer.render().expect("the camp renders");
    let warnings: Vec<String> = take_warnings()
        .into_iter()
        .filter(|w| w.contains("ToonShading::bands"))
        .collect();
    println!("{warnings:#?}");
    let converted = warnings
        .iter()
        .filter(|w| w.contains("ToonMaterial converted from \"models/camp.glb#Material"))
        .count();
    assert_eq!(converted, MATERIALS - GLASS, "one per converted material");
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("ToonMaterial { index: ")),
        "the handmade material by its index"
    );
    assert_eq!(warnings.len(), MATERIALS - GLASS + 1);
    assert!(
        warnings.iter().all(|w| !w.contains("AssetId<")),
        "a generic type name: {warnings:?}"
    );
}

/// Scenes that come and go: the camp spawned, drawn and despawned again and again. Its
/// toon copies go with its meshes and are made again for the next instance (the cache
/// holds them by id), and neither the copies, the scene's entities nor any kind of wgpu
/// object grows from one instance to the next.
#[test]
fn a_despawned_gltf_scene_leaves_nothing_behind() {
    const WARM_UP: u32 = 2;
    const CYCLES: u32 = 6;
    let _gpu = gpu_lock();
    let mut renderer = camp_renderer();
    renderer.app_mut().add_plugins(NprPlugin);
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    spawn_npr_camera(world, target);
    // The file stays loaded: what is tested is the instances, not reloading.
    let _scene = camp_scene(world);
    // (entities, toon materials, wgpu objects) once the instance is gone.
    let mut after_warm_up = None;
    for cycle in 0..CYCLES {
        let world = renderer.app_mut().world_mut();
        let root = camp(world);
        renderer.render().expect("the camp renders");
        let world = renderer.app_mut().world_mut();
        assert_eq!(
            census(world).0,
            PRIMITIVES - GLASS,
            "cycle {cycle}: converted"
        );
        world.entity_mut(root).despawn();
        for _ in 0..3 {
            renderer.update().unwrap_or_else(|e| panic!("{e}"));
        }
        let world = renderer.app_mut().world_mut();
        let state = (
            world.entities().count_spawned(),
            world.resource::<Assets<ToonMaterial>>().len(),
        );
        assert_eq!(state.1, 0, "cycle {cycle}: toon copies outlive their scene");
        if cycle + 1 == WARM_UP {
            after_warm_up = Some((state, wgpu_objects(&mut renderer)));
        }
    }
    let (state, objects) = after_warm_up.unwrap();
    let world = renderer.app_mut().world_mut();
    assert_eq!(
        world.entities().count_spawned(),
        state.0,
        "entities left by {} instances",
        CYCLES - WARM_UP
    );
    assert_no_object_kind_grew(&objects, &wgpu_objects(&mut renderer), CYCLES - WARM_UP);
    let conversions = renderer
        .app_mut()
        .world()
        .resource::<ToonSceneCache>()
        .conversions();
    // Each instance made its copies anew (none was alive to reuse).
    assert_eq!(conversions, CYCLES as usize * (MATERIALS - 1));
    assert!(take_warnings().is_empty());
}
