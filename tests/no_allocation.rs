//! The hot loop allocates nothing: tracing camera paths, by either integrator, with every strategy
//! and on scenes with Phong, mirror and Lambertian surfaces, makes no heap allocation, per ray or per sample. A counting global allocator watches this test binary's main thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use pathlab_render::integrator_choice::Integrator;
use pathlab_render::render::RenderJob;
use pathlab_render::scene_file::load_scene;
use pathlab_render::settings::RenderSettings;
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy};

/// The system allocator, counting allocations made by threads that ask for it.
struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`; the counters are thread-local cells
// with const initialisers, which do not allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|count| count.set(count.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        unsafe { System.dealloc(pointer, layout) }
    }

    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|count| count.set(count.get() + 1));
        }
        unsafe { System.realloc(pointer, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Allocations made while `work` runs on this thread.
fn allocations_during(work: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|count| count.set(0));
    COUNTING.with(|counting| counting.set(true));
    work();
    COUNTING.with(|counting| counting.set(false));
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn tracing_paths_allocates_nothing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for scene_file in ["assets/scenes/cornell-box.toml", "assets/scenes/veach-mis.toml"] {
        let loaded = load_scene(&root.join(scene_file)).expect("bundled scene loads");
        let camera = loaded.scene.camera(&loaded.camera, 16, 16).expect("camera");
        for integrator in Integrator::ALL {
            for direct in DirectStrategy::ALL {
                for indirect in IndirectStrategy::ALL {
                    let settings =
                        RenderSettings { direct, indirect, max_depth: 8, integrator, ..RenderSettings::default() };
                    let job = RenderJob { scene: &loaded.scene, camera, settings, seed: 5 };
                    // The first query of a thread sets up its traversal state and, for the
                    // wavefront, its batch; that is not per ray.
                    job.trace_row(0, 0, 1, |_, _, _| {});
                    let mut rays = 0u64;
                    let count = allocations_during(|| {
                        for y in 0..16 {
                            job.trace_row(y, 0, 4, |_, _, path| rays += u64::from(path.rays));
                        }
                    });
                    assert!(rays > 1000, "{scene_file}: the paths must trace rays ({rays})");
                    assert_eq!(
                        count, 0,
                        "{scene_file} {integrator:?} {direct:?}/{indirect:?}: {count} allocations over {rays} rays"
                    );
                }
            }
        }
    }
}
