//! The counter sees allocations of the tracking thread, and only those.

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn counts_this_thread_only() {
    let tracking = vs_testkit::track();
    assert_eq!(tracking.count(), 0);
    let v: Vec<u8> = Vec::with_capacity(std::hint::black_box(64));
    assert_eq!(tracking.count(), 1);
    // another thread's 1000 allocations are not counted (spawning itself
    // allocates a few times on this thread: the handle, the name, the closure)
    std::thread::spawn(|| {
        for _ in 0..1000 {
            let w: Vec<u8> = Vec::with_capacity(std::hint::black_box(64));
            drop(w);
        }
    })
    .join()
    .ok();
    let after_thread = tracking.count();
    assert!((1..100).contains(&after_thread), "{after_thread}");
    drop(v);
    drop(tracking);
    // nothing is counted once the guard is dropped; a new guard starts at 0
    let _ = Vec::<u8>::with_capacity(std::hint::black_box(64));
    let t2 = vs_testkit::track();
    assert_eq!(t2.count(), 0);
}
