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
    asset::{AssetPath, LoadState},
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

/// A per-material rule of a [`ToonScene`] (see [`ToonScene::with_rule`]).
type ToonRule = dyn Fn(&ToonSource) -> Option<ToonChoice> + Send + Sync;

/// The per-material exceptions of a [`ToonScene`]; see [`ToonScene::with_material`] and
/// [`ToonScene::with_rule`].
#[derive(Clone, Default)]
pub struct ToonOverrides {
    by_name: HashMap<String, ToonChoice>,
    rule: Option<Arc<ToonRule>>,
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
    /// [`with_rule`](Self::with_rule)'s rule. A glTF name is Bevy's `GltfMaterialName`,
    /// read by reflection: it needs the type registered, which Bevy's default
    /// `reflect_auto_register` feature does (`bevy_gltf` itself does not); without it
    /// only asset labels (`"Material0"`) match.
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

    /// The `StandardMaterial` a toon material was converted from, if this cache made it.
    pub fn source_of(&self, converted: AssetId<ToonMaterial>) -> Option<AssetId<StandardMaterial>> {
        self.copies.iter().find_map(|(source, copies)| {
            copies
                .iter()
                .any(|(_, copy)| *copy == converted)
                .then_some(*source)
        })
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
            // `PostUpdate`), and before the asset events go out and toon materials are
            // set forward under a deferred default: a scene is toon from its first
            // drawn frame.
            .add_systems(
                PostUpdate,
                convert_toon_scenes
                    .before(super::forward::ToonForwardSystems)
                    .before(bevy::asset::AssetEventSystems),
            );
    }
}

/// What may need converting (or restoring) this frame.
type ChangedMeshes<'w, 's> = (
    // A mesh given a StandardMaterial (a converted one too: that is its new source).
    Query<'w, 's, Entity, Changed<MeshMaterial3d<StandardMaterial>>>,
    // Anything moved, with what is under it: a glTF node carries its meshes as
    // children, so the mesh entities themselves keep their parent.
    Query<'w, 's, Entity, Changed<ChildOf>>,
    Query<'w, 's, Entity, Changed<ToonScene>>,
    RemovedComponents<'w, 's, ToonScene>,
    RemovedComponents<'w, 's, ChildOf>,
    MessageReader<'w, 's, AssetEvent<StandardMaterial>>,
);

/// Converts the meshes that appeared or changed under a [`ToonScene`], restores those
/// that left one, and updates toon copies whose source material changed. Exclusive:
/// a glTF material's name is read through reflection, which needs the whole world.
fn convert_toon_scenes(world: &mut World, changes: &mut SystemState<ChangedMeshes>) {
    let Ok((meshes, moved, scenes, mut removed, mut orphaned, mut events)) = changes.get_mut(world)
    else {
        return;
    };
    let mut candidates: EntityHashSet = meshes.iter().collect();
    let roots: Vec<Entity> = (moved.iter().chain(orphaned.read()))
        .chain(scenes.iter().chain(removed.read()))
        .collect();
    let (mut modified, mut gone) = (Vec::new(), Vec::new());
    for event in events.read() {
        match *event {
            AssetEvent::Modified { id } => modified.push(id),
            AssetEvent::Removed { id } => gone.push(id),
            _ => {}
        }
    }
    for root in roots {
        collect_meshes(world, root, &mut candidates);
    }
    world.resource_scope(|world, mut cache: Mut<ToonSceneCache>| {
        for id in gone {
            cache.copies.remove(&id);
        }
        // A mesh whose material failed to load waits no more.
        let server = world.resource::<AssetServer>();
        let failed = |entity: &Entity| {
            let source = world
                .get::<MeshMaterial3d<StandardMaterial>>(*entity)
                .map(|m| m.id());
            source.is_some_and(|id| matches!(server.get_load_state(id), Some(LoadState::Failed(_))))
        };
        let waiting: Vec<Entity> = cache.waiting.drain().filter(|e| !failed(e)).collect();
        candidates.extend(waiting);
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
                    // The render method stays what `forward.rs` set it to.
                    let method = copy.base.opaque_render_method;
                    copy.base = material.clone();
                    copy.base.opaque_render_method = method;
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
    // A StandardMaterial the game set on a converted mesh is its new source.
    let Some(source) = entity_ref
        .get::<MeshMaterial3d<StandardMaterial>>()
        .map(|m| m.0.clone())
        .or_else(|| converted.clone())
    else {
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
                let mut entity = world.entity_mut(entity);
                entity.remove::<(MeshMaterial3d<ToonMaterial>, ToonConverted)>();
                if entity
                    .get::<MeshMaterial3d<StandardMaterial>>()
                    .map(|m| &m.0)
                    != Some(&source)
                {
                    entity.insert(MeshMaterial3d(source));
                }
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
#[path = "scene_tests.rs"]
mod tests;
