//! Toon shading for content that arrives with `StandardMaterial`s: [`ToonScene`] on a
//! scene's root converts every mesh under it, whenever it appears (glTF scenes spawn
//! asynchronously), and [`ToonMaterialExt::from_standard`] converts one material for
//! code that builds its own.
//!
//! A conversion keeps the whole `StandardMaterial` as the toon material's `base`
//! (colour and texture, normal map, emissive, alpha mode, double-sided, unlit, UV
//! transform, every other field), so the prepass, shadows and alpha modes behave as
//! before; only the lighting becomes [`ToonShading`]'s. Converted materials are cached
//! by source asset and shading: meshes that shared a material share its toon copy, and
//! a second instance of a scene converts nothing again.

use std::sync::Arc;

use bevy::{
    asset::AssetPath,
    ecs::{entity::EntityHashSet, system::SystemState},
    platform::collections::HashMap,
    prelude::*,
    reflect::ReflectRef,
};

use super::{ToonMaterial, ToonShading};

/// Builds a [`ToonMaterial`] from a `StandardMaterial`.
pub trait ToonMaterialExt {
    /// The toon material whose `base` is `standard` (every field, textures and alpha
    /// mode included) and whose lighting is `shading`. Cheap: the textures are handles,
    /// shared with `standard`.
    ///
    /// ```
    /// # use bevy::prelude::*;
    /// # use bevy_npr_ssao::prelude::*;
    /// let standard = StandardMaterial::from_color(Color::srgb(0.2, 0.6, 0.3));
    /// let toon = ToonMaterial::from_standard(&standard, ToonShading::default());
    /// assert_eq!(toon.base.base_color, standard.base_color);
    /// ```
    fn from_standard(standard: &StandardMaterial, shading: ToonShading) -> Self;
}

impl ToonMaterialExt for ToonMaterial {
    fn from_standard(standard: &StandardMaterial, shading: ToonShading) -> Self {
        ToonMaterial {
            base: standard.clone(),
            extension: shading,
        }
    }
}

/// What a [`ToonScene`] does with one of its materials.
#[derive(Clone, Debug, PartialEq)]
pub enum ToonChoice {
    /// Converted, lit by this shading.
    Toon(ToonShading),
    /// Left a `StandardMaterial` (glass, a screen, a material the game draws its way).
    Standard,
}

/// A material a [`ToonScene`] is about to convert, as its override rule sees it.
pub struct ToonSource<'a> {
    /// The source material.
    pub material: &'a StandardMaterial,
    /// Its name in the glTF file it came from (Bevy's `GltfMaterialName` on the mesh,
    /// read through reflection, so this crate needs no glTF dependency; registered
    /// with Bevy's default `reflect_auto_register` feature). `None` for other content.
    pub name: Option<&'a str>,
    /// Its asset path, where it was loaded (`"models/tree.gltf#Material0"`).
    pub path: Option<&'a AssetPath<'static>>,
    /// The mesh entity that uses it.
    pub entity: Entity,
}

/// The per-material exceptions of a [`ToonScene`]; see [`ToonScene::with_material`] and
/// [`ToonScene::with_rule`].
#[derive(Clone, Default)]
pub struct ToonOverrides {
    by_name: HashMap<String, ToonChoice>,
    rule: Option<Arc<dyn Fn(&ToonSource) -> Option<ToonChoice> + Send + Sync>>,
}

impl std::fmt::Debug for ToonOverrides {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ToonOverrides")
            .field("by_name", &self.by_name)
            .field("rule", &self.rule.as_ref().map(|_| "Fn"))
            .finish()
    }
}

/// Toon-shades a scene in one line: every mesh with a `MeshMaterial3d<StandardMaterial>`
/// on this entity or anywhere under it, now or later (a glTF scene that is still
/// loading, meshes spawned into it afterwards), is given a [`ToonMaterial`] built from
/// its material (see [`ToonMaterialExt::from_standard`]) and lit by `shading`.
///
/// ```no_run
/// # use bevy::prelude::*;
/// # use bevy_npr_ssao::prelude::*;
/// fn spawn(mut commands: Commands, assets: Res<AssetServer>) {
///     commands.spawn((
///         WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset("forest.gltf"))),
///         ToonScene::new(ToonShading::default())
///             .with_material("Glass", ToonChoice::Standard),
///     ));
/// }
/// ```
///
/// - **Shared stays shared.** One toon material per source material and shading, kept
///   while anything uses it: meshes that shared a material share its toon copy, a
///   second instance of the scene converts nothing again, and editing the source
///   material updates its toon copies.
/// - **Nested scenes.** The nearest `ToonScene` above a mesh decides.
/// - **Changing** `shading` or the overrides converts the scene's meshes again (from
///   their source materials).
/// - **Removing** the component gives every mesh it converted its `StandardMaterial`
///   back; so does moving a mesh out from under it.
///
/// Each converted mesh carries a [`ToonConverted`] naming its source material.
///
/// # Cost
/// Nothing per frame while no mesh appears or changes under a scene: it reacts to new
/// or changed materials, reparenting and its own changes. Each new mesh walks up to its
/// scene's root once.
#[derive(Component, Reflect, Clone, Debug, Default)]
#[reflect(Component, Default, Debug, Clone)]
pub struct ToonScene {
    /// How every material of the scene is lit, unless an override says otherwise.
    pub shading: ToonShading,
    /// Per-material exceptions (not reflected: they may hold a closure).
    #[reflect(ignore)]
    pub overrides: ToonOverrides,
}

impl ToonScene {
    /// Converts every material of the scene with `shading`.
    pub fn new(shading: ToonShading) -> Self {
        Self {
            shading,
            overrides: default(),
        }
    }

    /// The materials named `name` (in their glTF file, or by their asset path's label
    /// where they have no glTF name) get `choice` instead. Names are checked before
    /// [`with_rule`](Self::with_rule)'s rule.
    pub fn with_material(mut self, name: impl Into<String>, choice: ToonChoice) -> Self {
        self.overrides.by_name.insert(name.into(), choice);
        self
    }

    /// Asks `rule` about every material that no name override matched; `None` takes
    /// the scene's `shading`. For example, blended materials kept standard:
    /// `.with_rule(|source| (matches!(source.material.alpha_mode, AlphaMode::Blend)).then_some(ToonChoice::Standard))`.
    pub fn with_rule(
        mut self,
        rule: impl Fn(&ToonSource) -> Option<ToonChoice> + Send + Sync + 'static,
    ) -> Self {
        self.overrides.rule = Some(Arc::new(rule));
        self
    }

    /// What this scene does with `source`.
    pub fn choose(&self, source: &ToonSource) -> ToonChoice {
        let label = source.path.and_then(|path| path.label());
        let named = [source.name, label]
            .into_iter()
            .flatten()
            .find_map(|name| self.overrides.by_name.get(name));
        if let Some(choice) = named {
            return choice.clone();
        }
        self.overrides
            .rule
            .as_ref()
            .and_then(|rule| rule(source))
            .unwrap_or_else(|| ToonChoice::Toon(self.shading.clone()))
    }
}

/// On a mesh a [`ToonScene`] converted: the `StandardMaterial` it had, which it gets
/// back if the scene's component is removed or the mesh leaves the scene.
#[derive(Component, Reflect, Clone, Debug)]
#[reflect(Component, Debug, Clone)]
pub struct ToonConverted {
    /// The material the mesh had before.
    pub source: Handle<StandardMaterial>,
}

/// The toon copies of source materials, and the meshes waiting for theirs to load.
///
/// Copies are held by id, not by handle: a copy nothing uses any more is freed as any
/// asset is, and made again if a mesh needs it later.
#[derive(Resource, Default)]
pub struct ToonSceneCache {
    copies: HashMap<AssetId<StandardMaterial>, Vec<(ToonShading, AssetId<ToonMaterial>)>>,
    /// Meshes under a scene whose source material has not loaded yet.
    waiting: EntityHashSet,
    conversions: usize,
}

impl ToonSceneCache {
    /// How many toon materials scenes have made since the app started (a mesh that
    /// reuses a cached copy makes none).
    pub fn conversions(&self) -> usize {
        self.conversions
    }

    /// The toon copy of `source` lit by `shading`, made if there is none alive.
    fn copy(
        &mut self,
        source: AssetId<StandardMaterial>,
        material: &StandardMaterial,
        shading: &ToonShading,
        toon: &mut Assets<ToonMaterial>,
    ) -> Handle<ToonMaterial> {
        let copies = self.copies.entry(source).or_default();
        copies.retain(|(_, id)| toon.contains(*id));
        if let Some(handle) = copies
            .iter()
            .find(|(cached, _)| cached == shading)
            .and_then(|(_, id)| toon.get_strong_handle(*id))
        {
            return handle;
        }
        let handle = toon.add(ToonMaterial::from_standard(material, shading.clone()));
        copies.push((shading.clone(), handle.id()));
        self.conversions += 1;
        handle
    }
}

pub(crate) struct ToonScenePlugin;

impl Plugin for ToonScenePlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<ToonScene>()
            .register_type::<ToonConverted>()
            .init_resource::<ToonSceneCache>()
            // After scenes spawn (Bevy's `SpawnScene` schedule runs before
            // `PostUpdate`), so a scene is toon from its first drawn frame.
            .add_systems(PostUpdate, convert_toon_scenes);
    }
}

/// What may need converting (or restoring) this frame.
type ChangedMeshes<'w, 's> = (
    Query<
        'w,
        's,
        Entity,
        (
            Or<(With<MeshMaterial3d<StandardMaterial>>, With<ToonConverted>)>,
            Or<(Changed<MeshMaterial3d<StandardMaterial>>, Changed<ChildOf>)>,
        ),
    >,
    Query<'w, 's, Entity, Changed<ToonScene>>,
    RemovedComponents<'w, 's, ToonScene>,
    // A mesh taken out of its parent (and so, perhaps, out of its scene).
    RemovedComponents<'w, 's, ChildOf>,
    MessageReader<'w, 's, AssetEvent<StandardMaterial>>,
);

/// Converts the meshes that appeared or changed under a [`ToonScene`], restores those
/// that left one, and updates toon copies whose source material changed. Exclusive:
/// a glTF material's name is read through reflection, which needs the whole world.
fn convert_toon_scenes(world: &mut World, changes: &mut SystemState<ChangedMeshes>) {
    let Ok((meshes, scenes, mut removed, mut orphaned, mut events)) = changes.get_mut(world) else {
        return;
    };
    let mut candidates: EntityHashSet = meshes.iter().chain(orphaned.read()).collect();
    let roots: Vec<Entity> = scenes.iter().chain(removed.read()).collect();
    let modified: Vec<AssetId<StandardMaterial>> = events
        .read()
        .filter_map(|event| match *event {
            AssetEvent::Modified { id } => Some(id),
            _ => None,
        })
        .collect();
    for root in roots {
        collect_meshes(world, root, &mut candidates);
    }
    world.resource_scope(|world, mut cache: Mut<ToonSceneCache>| {
        candidates.extend(cache.waiting.drain());
        if candidates.is_empty() && modified.is_empty() {
            return;
        }
        update_copies(world, &cache, &modified);
        let name_reader = GltfNameReader::new(world);
        for entity in candidates {
            convert(world, entity, &mut cache, &name_reader);
        }
    });
}

/// `root` and every entity under it that has, or had, a `StandardMaterial`.
fn collect_meshes(world: &World, root: Entity, out: &mut EntityHashSet) {
    let mut stack = vec![root];
    while let Some(entity) = stack.pop() {
        let Ok(entity_ref) = world.get_entity(entity) else {
            continue;
        };
        if entity_ref.contains::<MeshMaterial3d<StandardMaterial>>()
            || entity_ref.contains::<ToonConverted>()
        {
            out.insert(entity);
        }
        if let Some(children) = entity_ref.get::<Children>() {
            stack.extend(children.iter());
        }
    }
}

/// The nearest [`ToonScene`] at or above `entity`.
fn scene_of(world: &World, entity: Entity) -> Option<&ToonScene> {
    let mut current = entity;
    loop {
        let entity_ref = world.get_entity(current).ok()?;
        if let Some(scene) = entity_ref.get::<ToonScene>() {
            return Some(scene);
        }
        current = entity_ref.get::<ChildOf>()?.parent();
    }
}

/// A changed source material's toon copies take its new fields.
fn update_copies(
    world: &mut World,
    cache: &ToonSceneCache,
    modified: &[AssetId<StandardMaterial>],
) {
    world.resource_scope(|world, mut toon: Mut<Assets<ToonMaterial>>| {
        let standard = world.resource::<Assets<StandardMaterial>>();
        for source in modified {
            let (Some(copies), Some(material)) = (cache.copies.get(source), standard.get(*source))
            else {
                continue;
            };
            for (_, id) in copies {
                if let Some(mut copy) = toon.get_mut(*id) {
                    copy.base = material.clone();
                }
            }
        }
    });
}

/// Gives `entity` the material its scene chooses for it (or its own back).
fn convert(world: &mut World, entity: Entity, cache: &mut ToonSceneCache, names: &GltfNameReader) {
    let Ok(entity_ref) = world.get_entity(entity) else {
        return;
    };
    let converted = entity_ref.get::<ToonConverted>().map(|c| c.source.clone());
    let Some(source) = converted.clone().or_else(|| {
        entity_ref
            .get::<MeshMaterial3d<StandardMaterial>>()
            .map(|m| m.0.clone())
    }) else {
        return;
    };
    let choice = match scene_of(world, entity) {
        None => ToonChoice::Standard,
        Some(scene) => {
            let Some(material) = world.resource::<Assets<StandardMaterial>>().get(&source) else {
                // Still loading: converted when it arrives.
                cache.waiting.insert(entity);
                return;
            };
            scene.choose(&ToonSource {
                material,
                name: names.name(world, entity),
                path: source.path(),
                entity,
            })
        }
    };
    match choice {
        ToonChoice::Standard => {
            if converted.is_some() {
                world
                    .entity_mut(entity)
                    .remove::<(MeshMaterial3d<ToonMaterial>, ToonConverted)>()
                    .insert(MeshMaterial3d(source));
            }
        }
        ToonChoice::Toon(shading) => {
            let toon = world.resource_scope(|world, mut toon: Mut<Assets<ToonMaterial>>| {
                let standard = world.resource::<Assets<StandardMaterial>>();
                let material = standard.get(&source)?;
                Some(cache.copy(source.id(), material, &shading, &mut toon))
            });
            let Some(toon) = toon else {
                return;
            };
            let mut entity = world.entity_mut(entity);
            if entity.get::<MeshMaterial3d<ToonMaterial>>().map(|m| &m.0) != Some(&toon) {
                entity.insert(MeshMaterial3d(toon));
            }
            entity
                .remove::<MeshMaterial3d<StandardMaterial>>()
                .insert(ToonConverted { source });
        }
    }
}

/// The type path of Bevy's `GltfMaterialName` (checked against the type in the tests).
const GLTF_MATERIAL_NAME: &str = "bevy_gltf::assets::GltfMaterialName";

/// Reads Bevy's `GltfMaterialName` (a tuple struct around a `String`) by reflection,
/// when the app registered it.
struct GltfNameReader(Option<ReflectComponent>);

impl GltfNameReader {
    fn new(world: &World) -> Self {
        let registry = world.get_resource::<AppTypeRegistry>().map(|r| r.read());
        Self(registry.and_then(|registry| {
            registry
                .get_with_type_path(GLTF_MATERIAL_NAME)
                .and_then(|registration| registration.data::<ReflectComponent>().cloned())
        }))
    }

    fn name<'w>(&self, world: &'w World, entity: Entity) -> Option<&'w str> {
        let component = self.0.as_ref()?.reflect(world.get_entity(entity).ok()?)?;
        let ReflectRef::TupleStruct(name) = component.reflect_ref() else {
            return None;
        };
        name.field(0)?
            .try_downcast_ref::<String>()
            .map(String::as_str)
    }
}

#[cfg(test)]
mod tests {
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

        // Removing the component restores every mesh it converted.
        app.world_mut().entity_mut(scene.root).remove::<ToonScene>();
        app.update();
        for entity in scene.shared {
            assert_eq!(toon_of(&app, entity), None);
            let material = app.world().get::<MeshMaterial3d<StandardMaterial>>(entity);
            assert_eq!(material.map(|m| &m.0), Some(&materials[0]));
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
}
