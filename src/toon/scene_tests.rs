//! Tests of `ToonScene`: an app without rendering, a scene of plain entities.

use super::*;

use bevy::{gltf::GltfMaterialName, reflect::TypePath};

#[test]
fn the_gltf_material_name_is_where_bevy_keeps_it() {
    assert_eq!(GltfMaterialName::type_path(), GLTF_MATERIAL_NAME);
}

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, AssetPlugin::default()))
        .init_asset::<Image>()
        .init_asset::<StandardMaterial>()
        .init_asset::<ToonMaterial>()
        .register_type::<GltfMaterialName>()
        .add_plugins(ToonScenePlugin);
    app
}

fn standard(app: &mut App, material: StandardMaterial) -> Handle<StandardMaterial> {
    app.world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(material)
}

fn toon_of(app: &App, entity: Entity) -> Option<Handle<ToonMaterial>> {
    let entity = app.world().entity(entity);
    assert_eq!(
        entity.contains::<MeshMaterial3d<ToonMaterial>>(),
        !entity.contains::<MeshMaterial3d<StandardMaterial>>(),
        "a mesh has exactly one of the two materials"
    );
    entity
        .get::<MeshMaterial3d<ToonMaterial>>()
        .map(|m| m.0.clone())
}

fn toon_count(app: &App) -> usize {
    app.world().resource::<Assets<ToonMaterial>>().len()
}

/// Materials of a small game scene: `shared` (textured, on three meshes, one of
/// them two levels down), `leaves` (alpha-masked), `sign` (unlit) and `glass`
/// (blended, kept standard by name).
struct Scene {
    root: Entity,
    /// A node without a material, holding the deep shared mesh and the leaves.
    branch: Entity,
    shared: [Entity; 3],
    leaves: Entity,
    sign: Entity,
    glass: Entity,
}

fn spawn_scene(app: &mut App, materials: &[Handle<StandardMaterial>; 4]) -> Scene {
    let [shared, leaves, sign, glass] = materials.clone();
    let world = app.world_mut();
    let root = world
        .spawn(
            ToonScene::new(ToonShading {
                bands: 4,
                ..default()
            })
            .with_material("Glass", ToonChoice::Standard),
        )
        .id();
    let mesh = |world: &mut World, parent: Entity, material: &Handle<StandardMaterial>| {
        world
            .spawn((MeshMaterial3d(material.clone()), ChildOf(parent)))
            .id()
    };
    let trunk = mesh(world, root, &shared);
    let branch = world.spawn(ChildOf(trunk)).id();
    let deep = mesh(world, branch, &shared);
    let shared = [trunk, mesh(world, root, &shared), deep];
    let leaves = mesh(world, branch, &leaves);
    let sign = mesh(world, root, &sign);
    let glass = mesh(world, root, &glass);
    world
        .entity_mut(glass)
        .insert(GltfMaterialName("Glass".into()));
    Scene {
        root,
        branch,
        shared,
        leaves,
        sign,
        glass,
    }
}

fn scene_materials(app: &mut App) -> [Handle<StandardMaterial>; 4] {
    let texture = app
        .world_mut()
        .resource_mut::<Assets<Image>>()
        .add(Image::default());
    [
        standard(
            app,
            StandardMaterial {
                base_color: Color::srgb(0.6, 0.4, 0.2),
                base_color_texture: Some(texture.clone()),
                normal_map_texture: Some(texture),
                emissive: LinearRgba::rgb(0.1, 0.0, 0.0),
                double_sided: true,
                cull_mode: None,
                ..default()
            },
        ),
        standard(
            app,
            StandardMaterial {
                alpha_mode: AlphaMode::Mask(0.4),
                ..default()
            },
        ),
        standard(
            app,
            StandardMaterial {
                unlit: true,
                ..default()
            },
        ),
        standard(
            app,
            StandardMaterial {
                alpha_mode: AlphaMode::Blend,
                ..default()
            },
        ),
    ]
}

#[test]
fn a_scene_converts_once_per_material_and_keeps_every_field() {
    let mut app = app();
    let materials = scene_materials(&mut app);
    let scene = spawn_scene(&mut app, &materials);
    app.update();

    // Three toon materials for the four sources: the glass stays standard.
    assert_eq!(toon_count(&app), 3);
    assert_eq!(app.world().resource::<ToonSceneCache>().conversions(), 3);
    let shared: Vec<_> = scene.shared.iter().map(|e| toon_of(&app, *e)).collect();
    assert!(shared[0].is_some());
    assert!(
        shared.iter().all(|h| *h == shared[0]),
        "shared stays shared"
    );
    assert_eq!(toon_of(&app, scene.glass), None);

    let toon = app.world().resource::<Assets<ToonMaterial>>();
    let standard = app.world().resource::<Assets<StandardMaterial>>();
    let copy = toon.get(shared[0].as_ref().unwrap()).unwrap();
    let source = standard.get(&materials[0]).unwrap();
    assert_eq!(copy.base.base_color, source.base_color);
    assert_eq!(copy.base.base_color_texture, source.base_color_texture);
    assert_eq!(copy.base.normal_map_texture, source.normal_map_texture);
    assert_eq!(copy.base.emissive, source.emissive);
    assert!(copy.base.double_sided && copy.base.cull_mode.is_none());
    assert_eq!(copy.extension.bands, 4);
    let leaves = toon.get(&toon_of(&app, scene.leaves).unwrap()).unwrap();
    assert_eq!(leaves.base.alpha_mode, AlphaMode::Mask(0.4));
    let sign = toon.get(&toon_of(&app, scene.sign).unwrap()).unwrap();
    assert!(sign.base.unlit);
    let converted = app.world().get::<ToonConverted>(scene.leaves).unwrap();
    assert_eq!(converted.source, materials[1]);

    // A second instance converts nothing new.
    let second = spawn_scene(&mut app, &materials);
    app.update();
    assert_eq!(toon_count(&app), 3);
    assert_eq!(app.world().resource::<ToonSceneCache>().conversions(), 3);
    assert_eq!(toon_of(&app, second.shared[2]), shared[0]);

    // A mesh added later, deep in the scene, is converted too.
    let late = standard_mesh_under(&mut app, scene.shared[2]);
    app.update();
    assert!(toon_of(&app, late).is_some());
    assert_eq!(toon_count(&app), 4);
}

fn standard_mesh_under(app: &mut App, parent: Entity) -> Entity {
    let material = standard(app, StandardMaterial::default());
    app.world_mut()
        .spawn((MeshMaterial3d(material), ChildOf(parent)))
        .id()
}

#[test]
fn rules_edits_and_removal() {
    let mut app = app();
    let materials = scene_materials(&mut app);
    let scene = spawn_scene(&mut app, &materials);
    // The rule keeps alpha-masked materials standard; names come first (glass).
    app.world_mut().entity_mut(scene.root).insert(
        ToonScene::new(ToonShading::default())
            .with_material("Glass", ToonChoice::Toon(ToonShading::default()))
            .with_rule(|source| {
                matches!(source.material.alpha_mode, AlphaMode::Mask(_))
                    .then_some(ToonChoice::Standard)
            }),
    );
    app.update();
    assert_eq!(toon_of(&app, scene.leaves), None);
    assert!(toon_of(&app, scene.glass).is_some());

    // Editing a source material updates its toon copy.
    let colour = Color::srgb(0.1, 0.9, 0.1);
    app.world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .get_mut(&materials[0])
        .unwrap()
        .base_color = colour;
    app.update();
    app.update();
    let copy = toon_of(&app, scene.shared[0]).unwrap();
    let toon = app.world().resource::<Assets<ToonMaterial>>();
    assert_eq!(toon.get(&copy).unwrap().base.base_color, colour);

    // Moving a mesh out of the scene gives it its material back.
    app.world_mut().entity_mut(scene.sign).remove::<ChildOf>();
    app.update();
    assert_eq!(toon_of(&app, scene.sign), None);

    // So does moving a node without a material that holds meshes, and moving it back
    // converts them again.
    let outside = app.world_mut().spawn_empty().id();
    app.world_mut()
        .entity_mut(scene.branch)
        .insert(ChildOf(outside));
    app.update();
    assert_eq!(toon_of(&app, scene.shared[2]), None);
    app.world_mut()
        .entity_mut(scene.branch)
        .insert(ChildOf(scene.root));
    app.update();
    assert_eq!(
        toon_of(&app, scene.shared[2]),
        toon_of(&app, scene.shared[0])
    );

    // A StandardMaterial the game sets on a converted mesh is converted in turn.
    let red = Color::srgb(0.9, 0.0, 0.0);
    let flash = standard(&mut app, StandardMaterial::from_color(red));
    app.world_mut()
        .entity_mut(scene.shared[1])
        .insert(MeshMaterial3d(flash.clone()));
    app.update();
    let copy = toon_of(&app, scene.shared[1]).unwrap();
    let toon = app.world().resource::<Assets<ToonMaterial>>();
    assert_eq!(toon.get(&copy).unwrap().base.base_color, red);
    let converted = app.world().get::<ToonConverted>(scene.shared[1]).unwrap();
    assert_eq!(converted.source, flash);

    // Removing the component restores every mesh it converted, each to its last
    // source.
    app.world_mut().entity_mut(scene.root).remove::<ToonScene>();
    app.update();
    for (entity, source) in scene
        .shared
        .into_iter()
        .zip([&materials[0], &flash, &materials[0]])
    {
        assert_eq!(toon_of(&app, entity), None);
        let material = app.world().get::<MeshMaterial3d<StandardMaterial>>(entity);
        assert_eq!(material.map(|m| &m.0), Some(source));
        assert!(app.world().get::<ToonConverted>(entity).is_none());
    }
}

#[test]
fn a_material_that_loads_later_is_converted_when_it_arrives() {
    let mut app = app();
    let handle = app
        .world()
        .resource::<Assets<StandardMaterial>>()
        .reserve_handle();
    let root = app
        .world_mut()
        .spawn(ToonScene::new(ToonShading::default()))
        .id();
    let mesh = app
        .world_mut()
        .spawn((MeshMaterial3d(handle.clone()), ChildOf(root)))
        .id();
    app.update();
    assert_eq!(toon_of(&app, mesh), None);
    app.world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .insert(&handle, StandardMaterial::default())
        .unwrap();
    app.update();
    assert!(toon_of(&app, mesh).is_some());
}
