//! Compile-time check that `ufss-flight` is `no_std` all the way down.
//!
//! This crate is `#![no_std]` and defines the `panic_handler` lang item. If `ufss-flight` or any
//! of its dependencies pulled in `std`, the build would fail with "duplicate lang item
//! `panic_impl`". It is a default workspace member, so `cargo build`/`cargo test` runs the check.
#![no_std]
#![forbid(unsafe_code)]

use ufss_flight::ud::{CovarianceFilter, UdFilter};

/// A function that instantiates the flight filter, so the generic code is compiled here too.
pub fn one_cycle(z: f32) -> f32 {
    match UdFilter::<f32, 2>::from_diagonal([0.0, 0.0], [1.0, 1.0]) {
        Ok(mut f) => {
            let _ = f.update(z, &[1.0, 0.0], 0.5, None);
            f.x()[0]
        }
        Err(_) => f32::NAN,
    }
}

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
