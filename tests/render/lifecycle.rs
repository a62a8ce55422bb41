//! 120 lifecycles (twice: with our components and without): cameras, every other one
//! deferred, with every component spawned, rendered, resized, toggled and despawned;
//! shadowed toon lights and outlined meshes spawned and despawned. Our render-world
//! state returns to nothing after each cycle, wgpu holds no more objects of any kind
//! after the cycles than before them, and the process grows no faster than the same
//! loop with plain Bevy cameras that have the same prepasses.

use bevy::{
    camera::RenderTarget,
    core_pipeline::prepass::{DeferredPrepass, DepthPrepass, NormalPrepass},
    prelude::*,
    render::{RenderApp, sync_world::RenderEntity},
};
use bevy_npr_ssao::{headless::HeadlessRenderer, prelude::*};

use crate::common::*;

const SIZE: UVec2 = UVec2::new(48, 40);
const CYCLES: u32 = 120;
/// Cycles run before memory is measured: caches and pools fill during them.
const WARM_UP: u32 = 40;

/// Render-world entities holding any component of ours (type path in this crate).
fn our_render_components(renderer: &mut HeadlessRenderer) -> usize {
    let render_world = renderer.app_mut().sub_app_mut(RenderApp).world_mut();
    let ours: Vec<_> = render_world
        .components()
        .iter_registered()
        .filter(|info| info.name().to_string().starts_with("bevy_npr_ssao::"))
        .map(|info| info.id())
        .collect();
    let mut query = render_world.query::<EntityRef>();
    query
        .iter(render_world)
        .filter(|entity| ours.iter().any(|&id| entity.contains_id(id)))
        .count()
}

/// The names of our components on the render entity of the main-world `entity`.
fn our_components_on(renderer: &mut HeadlessRenderer, entity: Entity) -> Vec<String> {
    let app = renderer.app_mut();
    let Some(render_entity) = app.world().get::<RenderEntity>(entity).map(|r| r.id()) else {
        return Vec::new();
    };
    let render_world = app.sub_app_mut(RenderApp).world_mut();
    let Ok(entity) = render_world.get_entity(render_entity) else {
        return Vec::new();
    };
    render_world
        .components()
        .iter_registered()
        .filter(|info| info.name().to_string().starts_with("bevy_npr_ssao::"))
        .filter(|info| entity.contains_id(info.id()))
        .map(|info| info.name().to_string())
        .collect()
}

/// Pipelines the render world's cache holds.
fn pipelines(renderer: &mut HeadlessRenderer) -> usize {
    let render_world = renderer.app_mut().sub_app_mut(RenderApp).world_mut();
    render_world
        .resource::<bevy::render::render_resource::PipelineCache>()
        .pipelines()
        .count()
}

/// Resident memory of this process, in kilobytes.
fn resident_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

fn update(renderer: &mut HeadlessRenderer) {
    renderer.update().unwrap_or_else(|e| panic!("{e}"));
}

/// One lifecycle; `npr` puts our components on the camera, otherwise only the
/// prepasses they would pull in.
fn cycle(renderer: &mut HeadlessRenderer, npr: bool, i: u32) {
    let target = renderer.target();
    let world = renderer.app_mut().world_mut();
    let view = View::new(Vec3::new(2.2, 1.8, 2.2), Vec3::new(0.0, 0.3, 0.0));
    let mut camera = world.spawn((
        Camera3d::default(),
        RenderTarget::Image(target.into()),
        view.transform(),
        view.projection(),
        DepthPrepass,
        NormalPrepass,
    ));
    if i % 2 == 1 {
        // Every other camera is deferred (toon meshes are then drawn forward).
        camera.insert(DeferredPrepass);
    }
    if npr {
        camera.insert((Ssao::high(), Outlines::default(), NprDebugView::Off));
    }
    let camera = camera.id();
    let light = world
        .spawn((
            // Shadowed: its six shadow views come and go with it.
            PointLight {
                shadow_maps_enabled: true,
                ..default()
            },
            ToonLight::default(),
            Transform::from_xyz(1.0, 2.0, 1.0),
        ))
        .id();
    let mesh = world.resource_mut::<Assets<Mesh>>().add(Sphere::new(0.3));
    let material = world
        .resource_mut::<Assets<ToonMaterial>>()
        .add(ToonMaterial {
            base: StandardMaterial::default(),
            extension: ToonShading::default(),
        });
    let mut sphere = world.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(material),
        Transform::from_xyz(0.0, 1.5, 0.0),
    ));
    if npr {
        // Per-entity lines: their mask, its depth and the line pass come and go too.
        sphere.insert(EntityOutline::default());
    }
    let sphere = sphere.id();
    update(renderer);
    // Resize the viewport, switch the AO resolution and the debug view.
    let world = renderer.app_mut().world_mut();
    world.entity_mut(camera).insert(Camera {
        viewport: Some(bevy::camera::Viewport {
            physical_position: UVec2::ZERO,
            physical_size: SIZE / 2 + UVec2::splat(i % 7),
            ..default()
        }),
        ..default()
    });
    if npr {
        // Half resolution, the bilateral blur (its own passes) and a debug view.
        let ssao = Ssao {
            blur: AoBlur::bilateral(),
            ..Ssao::low()
        };
        world
            .entity_mut(camera)
            .insert((ssao, NprDebugView::BlurredAo));
        world
            .entity_mut(sphere)
            .insert(EntityOutline::x_ray(Color::WHITE));
    }
    update(renderer);
    // Components off, and on again.
    let world = renderer.app_mut().world_mut();
    if npr {
        world
            .entity_mut(camera)
            .remove::<(Ssao, Outlines, NprDebugView)>();
        world.entity_mut(sphere).remove::<EntityOutline>();
        update(renderer);
        // The camera lives on, but none of our state on its render entity does.
        let left = our_components_on(renderer, camera);
        assert!(
            left.is_empty(),
            "cycle {i}: with our components removed, the camera's render entity keeps {left:?}"
        );
        renderer
            .app_mut()
            .world_mut()
            .entity_mut(camera)
            .insert((Ssao::high(), Outlines::default()));
        renderer
            .app_mut()
            .world_mut()
            .entity_mut(sphere)
            .insert(EntityOutline::default());
    }
    update(renderer);
    let world = renderer.app_mut().world_mut();
    world.despawn(camera);
    world.despawn(light);
    world.despawn(sphere);
    update(renderer);
}

/// Runs the loop; returns the growth of resident memory per cycle after warm-up, in
/// kilobytes.
fn run(npr: bool) -> f64 {
    let _gpu = gpu_lock();
    let mut renderer = renderer(SIZE);
    renderer.app_mut().add_plugins(NprPlugin);
    // The light's six cube faces at 64 texels: their views are what is tested, not
    // their pixels.
    renderer
        .app_mut()
        .insert_resource(bevy::light::PointLightShadowMap { size: 64 });
    spawn_box_on_plane(renderer.app_mut().world_mut(), 1.0, true);
    renderer.settle().unwrap_or_else(|e| panic!("{e}"));
    let baseline = our_render_components(&mut renderer);
    let (mut start_kb, mut start_pipelines, mut start_objects) = (0, 0, Vec::new());
    for i in 0..CYCLES {
        if i == WARM_UP {
            start_kb = resident_kb();
            start_pipelines = pipelines(&mut renderer);
            start_objects = wgpu_objects(&mut renderer);
        }
        if i > WARM_UP && i % 40 == 0 {
            println!(
                "cycle {i}: {} KB resident, {} pipelines, wgpu objects {:?}",
                resident_kb(),
                pipelines(&mut renderer),
                wgpu_objects(&mut renderer)
            );
        }
        cycle(&mut renderer, npr, i);
        let left = our_render_components(&mut renderer);
        assert_eq!(
            left, baseline,
            "cycle {i}: {left} render-world entities hold our components, {baseline} before"
        );
    }
    assert_eq!(
        pipelines(&mut renderer),
        start_pipelines,
        "pipelines keep being created"
    );
    // Every cycle ends in the same state, so each kind's count is back where it was
    // after the warm-up.
    assert_no_object_kind_grew(
        &start_objects,
        &wgpu_objects(&mut renderer),
        CYCLES - WARM_UP,
    );
    // Its deferred cameras warn that toon meshes are drawn forward: taken here, while it
    // holds the GPU, so that the next test's warnings are its own.
    let _ = take_warnings();
    let grown = resident_kb() as f64 - start_kb as f64;
    grown / (CYCLES - WARM_UP) as f64
}

#[test]
fn lifecycles_leave_nothing_behind() {
    let plain = run(false);
    let ours = run(true);
    println!(
        "resident memory growth per cycle over {} cycles: plain cameras with prepasses \
         {plain:.1} KB, with every NPR component {ours:.1} KB",
        CYCLES - WARM_UP
    );
    // Resident memory is the whole process's: tests running beside this one (the
    // reference's ray tracing allocates) move it by about 15 KB a cycle. The bound
    // still catches a leak like the one this test found (1,500 KB a cycle).
    assert!(
        ours <= plain + 64.0,
        "ours grows {ours:.1} KB a cycle, plain Bevy with prepasses {plain:.1} KB"
    );
}
