//! Lines per entity: [`EntityOutline`] on any mesh entity, whatever its material.
//!
//! How it reaches the screen, per 3D camera that sees a marked entity (nothing runs, and
//! nothing is allocated, while none does):
//! 1. **mask** (`mask.rs`): the marked meshes only, drawn by Bevy's mesh pipeline
//!    (skinned and morphed meshes at their pose) into an `R8Unorm` texture of the
//!    target's size, each writing its style's slot, with a depth buffer of its own so
//!    the nearest marked surface wins. A line that is not x-ray drops the fragments a
//!    nearer surface of the scene covers (the view's depth buffer); an x-ray one
//!    keeps all.
//! 2. **lines** (`lines.rs`): a fullscreen pass over the camera's colour, before
//!    tonemapping and after the camera's own `Outlines`: every pixel outside a marked
//!    shape within its style's width of it takes the style's colour, anti-aliased by
//!    distance.
//!
//! `EntityOutline::Hidden` meshes are drawn into the mask too (where visible), and a
//! camera with `Outlines` reads the mask in its edge pass: no silhouette or crease of
//! the camera's on them.

mod lines;
mod mask;
mod mask_pipeline;
mod phase;

use bevy::{
    camera::{
        primitives::Aabb,
        visibility::{DynamicSkinnedMeshBounds, ViewVisibility},
    },
    mesh::{morph::MeshMorphWeights, skinning::SkinnedMesh},
    pbr::Lightmap,
    platform::collections::HashMap,
    prelude::*,
    render::{
        Extract, ExtractSchedule, RenderApp,
        render_resource::TextureUsages,
        sync_world::{MainEntity, MainEntityHashMap},
    },
};

use crate::validation::{Fixes, Sanitize, warn_when_invalid};

pub(crate) use mask::{EntityMaskViews, HIDDEN_SLOT};

/// Lines for one mesh entity, whatever its material (`StandardMaterial` included): a
/// selected unit, a hovered item, an interactable object. On an entity without a mesh
/// (a glTF scene's root, a unit's node) it applies to every mesh under it that has no
/// `EntityOutline` of its own. Composes with the camera's
/// [`Outlines`](super::Outlines) (drawn on top of them) and a toon material's
/// `MaterialOutline`. Respects `Visibility` and `RenderLayers`: a camera draws the lines
/// of the marked entities it sees. Every 3D camera draws them, with or without
/// `Outlines`.
///
/// # Cost
/// Nothing while no visible entity has one. Otherwise, per camera that sees one: each
/// marked mesh drawn once more (into an `R8Unorm` mask with a `Depth32Float` depth
/// buffer of its own, both the target's size: 5 bytes a pixel of the target), and one
/// fullscreen pass that reads `(2r + 1)^2` mask texels a pixel, `r` the widest line's
/// width rounded up. Once any entity has one, every 3D camera's depth texture is made
/// sampleable (`Camera3d::depth_texture_usages`, as Bevy's order-independent
/// transparency and depth of field do), so that a line that is not x-ray can tell
/// where its mesh is covered; it stays so.
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
pub enum EntityOutline {
    /// A line round the entity's shape on screen, outside it.
    Line {
        /// The line's colour (its alpha blends it over the scene).
        color: Color,
        /// Width in pixels, `0.5..=8` (`EntityOutline::MAX_WIDTH`).
        width: f32,
        /// Drawn through whatever stands in front (a unit behind a wall): the line
        /// follows the mesh's whole shape. Otherwise it follows what of the mesh is seen.
        /// The line follows the mesh's triangles: alpha-masked holes are filled.
        x_ray: bool,
    },
    /// No lines on this entity: neither the camera's silhouettes and creases nor one of
    /// its own (as `MaterialOutline::Hidden` does for a material).
    Hidden,
}

impl Default for EntityOutline {
    /// A 3-pixel orange selection line, not x-ray.
    fn default() -> Self {
        Self::line(Color::srgb(1.0, 0.55, 0.1))
    }
}

impl EntityOutline {
    /// The widest line, in pixels: the line pass reads `(2 * 8 + 1)^2` texels a pixel at
    /// this width.
    pub const MAX_WIDTH: f32 = 8.0;
    /// The least width, in pixels.
    pub const MIN_WIDTH: f32 = 0.5;
    /// Distinct line styles (colour and width) a frame draws; entities past them take
    /// the last one, with a warning.
    pub const MAX_STYLES: usize = 63;

    /// A 3-pixel line of `color`, hidden where the entity is.
    pub fn line(color: Color) -> Self {
        Self::Line {
            color,
            width: 3.0,
            x_ray: false,
        }
    }

    /// A 3-pixel line of `color`, drawn through whatever stands in front.
    pub fn x_ray(color: Color) -> Self {
        Self::Line {
            color,
            width: 3.0,
            x_ray: true,
        }
    }
}

/// The width clamps to `MIN_WIDTH..=MAX_WIDTH` (3 when not a number); a colour that is
/// not a number falls back to the default's.
impl Sanitize for EntityOutline {
    fn sanitized(&self) -> (Self, Vec<&'static str>) {
        let mut out = self.clone();
        let mut fixes = Fixes::default();
        if let EntityOutline::Line { color, width, .. } = &mut out {
            fixes.float("width", width, Self::MIN_WIDTH, Self::MAX_WIDTH, 3.0);
            let EntityOutline::Line { color: default, .. } = EntityOutline::default() else {
                unreachable!("the default is a line")
            };
            fixes.color("color", color, default);
        }
        (out, fixes.0)
    }
}

/// A marked entity as the render world sees it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ExtractedEntityOutline {
    /// Its style's slot in the mask, or [`HIDDEN_SLOT`].
    pub slot: u8,
    pub x_ray: bool,
    /// Whether it has a `Lightmap` (Bevy then binds its lightmapped mesh bind group;
    /// the render world's own flag for it is unset on the CPU-building path).
    pub lightmapped: bool,
    /// Its world-space bounding box (min, max), where it is known to hold the mesh: the
    /// line pass draws only over the part of the view that the boxes cover. `None` for
    /// morphed meshes and skinned ones without `DynamicSkinnedMeshBounds`, whose pose
    /// can leave their box.
    pub bounds: Option<[Vec3; 2]>,
}

/// The world-space box (min, max) of a local `aabb` placed by `transform`.
fn world_bounds(aabb: &Aabb, transform: &GlobalTransform) -> [Vec3; 2] {
    let (centre, half) = (Vec3::from(aabb.center), Vec3::from(aabb.half_extents));
    let matrix = transform.to_matrix();
    let mut bounds = [Vec3::INFINITY, Vec3::NEG_INFINITY];
    for corner in 0..8 {
        let sign = Vec3::new(
            if corner & 1 == 0 { -1.0 } else { 1.0 },
            if corner & 2 == 0 { -1.0 } else { 1.0 },
            if corner & 4 == 0 { -1.0 } else { 1.0 },
        );
        let point = matrix.transform_point3(centre + sign * half);
        bounds = [bounds[0].min(point), bounds[1].max(point)];
    }
    bounds
}

/// Render world: this frame's marked, visible entities and their line styles (slot `i`
/// is `styles[i - 1]`).
#[derive(Resource, Default)]
pub(crate) struct EntityOutlines {
    pub entities: MainEntityHashMap<ExtractedEntityOutline>,
    /// (linear colour, width in pixels) of each slot.
    pub styles: Vec<(LinearRgba, f32)>,
}

impl EntityOutlines {
    /// Whether any entity has a line (not only `Hidden`).
    pub fn has_lines(&self) -> bool {
        !self.styles.is_empty()
    }

    /// The widest line of this frame, in whole pixels: the lines pass's search radius.
    pub fn radius(&self) -> u32 {
        let widest = self.styles.iter().map(|(_, w)| *w).fold(0.0, f32::max);
        widest.ceil() as u32
    }
}

pub(crate) struct EntityOutlinePlugin;

impl Plugin for EntityOutlinePlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<EntityOutline>()
            .add_systems(PostUpdate, sampleable_view_depth);
        warn_when_invalid::<EntityOutline>(app);
        app.add_plugins((mask::EntityMaskPlugin, lines::EntityLinesPlugin));
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<EntityOutlines>()
            .add_systems(ExtractSchedule, extract_entity_outlines);
    }
}

/// While a mesh has an [`EntityOutline`], every 3D camera's depth texture can be read
/// (the mask keeps a non-x-ray line's mesh where it is the visible surface).
fn sampleable_view_depth(
    outlines: Query<(), With<EntityOutline>>,
    mut cameras: Query<&mut Camera3d>,
) {
    if outlines.is_empty() {
        return;
    }
    let binding = TextureUsages::TEXTURE_BINDING.bits();
    for mut camera in &mut cameras {
        if camera.depth_texture_usages.0 & binding == 0 {
            camera.depth_texture_usages.0 |= binding;
        }
    }
}

/// Style key: the bits of the linear colour and width, so equal styles share a slot.
type StyleKey = [u32; 5];

/// A mesh the extraction may mark: whether it is visible and lightmapped, its bounds
/// and whether its pose can leave them.
type MarkableMesh = (
    &'static ViewVisibility,
    Has<Lightmap>,
    Option<&'static Aabb>,
    &'static GlobalTransform,
    Has<SkinnedMesh>,
    Has<DynamicSkinnedMeshBounds>,
    Has<MeshMorphWeights>,
);

fn extract_entity_outlines(
    mut outlines: ResMut<EntityOutlines>,
    marked: Extract<Query<(Entity, &EntityOutline)>>,
    meshes: Extract<Query<MarkableMesh, With<Mesh3d>>>,
    children: Extract<Query<&Children>>,
    mut warned: Local<bool>,
) {
    let outlines = &mut *outlines;
    outlines.entities.clear();
    outlines.styles.clear();
    let mut slots: HashMap<StyleKey, u8> = HashMap::default();
    for (entity, outline) in &marked {
        let (slot, x_ray) = match outline.sanitized().0 {
            EntityOutline::Hidden => (HIDDEN_SLOT, false),
            EntityOutline::Line {
                color,
                width,
                x_ray,
            } => {
                let color = color.to_linear();
                let [r, g, b, a] = color.to_f32_array().map(f32::to_bits);
                let key = [r, g, b, a, width.to_bits()];
                let slot = *slots.entry(key).or_insert_with(|| {
                    if outlines.styles.len() < EntityOutline::MAX_STYLES {
                        outlines.styles.push((color, width));
                    } else if !std::mem::replace(&mut *warned, true) {
                        warn!(
                            "more than {} distinct EntityOutline styles (colour and \
                             width) are visible; the others are drawn in the last one",
                            EntityOutline::MAX_STYLES
                        );
                    }
                    outlines.styles.len() as u8
                });
                (slot, x_ray)
            }
        };
        // The entity's own mesh, or, on an entity without one (a glTF scene's root, a
        // unit's node), every mesh under it that has no EntityOutline of its own.
        let mut stack = vec![entity];
        while let Some(current) = stack.pop() {
            if current != entity && marked.contains(current) {
                // Marked itself: its own outline decides, for it and under it.
                continue;
            }
            if let Ok((visibility, lightmapped, aabb, transform, skinned, followed, morphed)) =
                meshes.get(current)
            {
                // Bevy keeps a skinned mesh's box round its pose only with
                // `DynamicSkinnedMeshBounds` (glTF skins get it).
                let posed = (skinned && !followed) || morphed;
                if visibility.get() {
                    let extracted = ExtractedEntityOutline {
                        slot,
                        x_ray,
                        lightmapped,
                        bounds: aabb
                            .filter(|_| !posed)
                            .map(|aabb| world_bounds(aabb, transform)),
                    };
                    outlines
                        .entities
                        .insert(MainEntity::from(current), extracted);
                }
                if current == entity {
                    continue;
                }
            }
            if let Ok(below) = children.get(current) {
                stack.extend(below.iter());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_clamp_and_colours_fall_back() {
        let wild = EntityOutline::Line {
            color: Color::linear_rgb(f32::NAN, 0.0, 0.0),
            width: 100.0,
            x_ray: true,
        };
        let (fixed, fields) = wild.sanitized();
        assert_eq!(fields, ["width", "color"]);
        let EntityOutline::Line { width, color, .. } = fixed else {
            panic!("still a line");
        };
        assert_eq!(width, EntityOutline::MAX_WIDTH);
        assert!(
            color
                .to_linear()
                .to_f32_array()
                .iter()
                .all(|c| c.is_finite())
        );
        let EntityOutline::Line { width, .. } = (EntityOutline::Line {
            color: Color::WHITE,
            width: f32::NAN,
            x_ray: false,
        })
        .sanitized()
        .0
        else {
            panic!("still a line");
        };
        assert_eq!(width, 3.0);
        assert!(EntityOutline::Hidden.sanitized().1.is_empty());
        assert!(EntityOutline::default().sanitized().1.is_empty());
    }
}
