//! Reading plugin memory, always inside the fault guard.
//!
//! Everything a plugin hands the host (its table, the fluent-name array, returned state
//! buffers and waypoints, strings) is memory the host did not allocate and cannot check:
//! a lying length or an unterminated string reads past the plugin's allocation. Every such
//! read goes through this module, which checks what can be checked first (null, the
//! length against a cap, the alignment) and copies the bytes out inside
//! [`CallReport::during`], so that a fault while reading is reported like a fault in a
//! call (``plugin `NAME` crashed (SIGSEGV) during `fluents` ``, exit 1) instead of a bare
//! "Segmentation fault". Misaligned data is copied with `read_unaligned`. New plugin
//! answers (ABI 1.1 alternatives) read theirs with the same functions.

use crate::crash::CallReport;
use std::ffi::c_char;

/// Copy `len` values of `T` from plugin memory at `ptr`, in one bytewise copy (a state of
/// a few hundred bytes is read once per step the plugin answers). `what` names the data in
/// errors; `cap` is the largest `len` accepted. A null `ptr` is accepted only for `len == 0`.
pub(crate) fn read_slice<T: Copy>(
    report: &CallReport,
    ptr: *const T,
    len: usize,
    cap: usize,
    what: &str,
) -> Result<Vec<T>, String> {
    if len == 0 {
        return Ok(Vec::new());
    }
    if ptr.is_null() {
        return Err(format!("returned a null {what} with a length of {len}"));
    }
    if len > cap {
        return Err(format!(
            "returned a {what} of {len} entries, more than the cap of {cap}"
        ));
    }
    Ok(report.during(|| {
        let mut out: Vec<T> = Vec::with_capacity(len);
        // SAFETY: the plugin promises `len` readable values at `ptr`; if it lies, the fault
        // is reported by the guard around this copy. The copy is bytewise, so misaligned
        // data is read as aligned data is (as `read_unaligned` would, value by value), and
        // the `len` values are then initialised (`T: Copy`, the ABI's plain data).
        unsafe {
            std::ptr::copy_nonoverlapping(
                ptr.cast::<u8>(),
                out.as_mut_ptr().cast::<u8>(),
                len * std::mem::size_of::<T>(),
            );
            out.set_len(len);
        }
        out
    }))
}

/// Copy `len` bytes from plugin memory at `ptr` straight into a shared buffer (one
/// allocation: a state the search stores is read once per step the plugin answers), with
/// the checks of [`read_slice`].
pub(crate) fn read_shared(
    report: &CallReport,
    ptr: *const u8,
    len: usize,
    cap: usize,
    what: &str,
) -> Result<std::sync::Arc<[u8]>, String> {
    if len == 0 {
        return Ok(std::sync::Arc::from(&[][..]));
    }
    if ptr.is_null() {
        return Err(format!("returned a null {what} with a length of {len}"));
    }
    if len > cap {
        return Err(format!(
            "returned a {what} of {len} entries, more than the cap of {cap}"
        ));
    }
    // SAFETY: the plugin promises `len` readable bytes at `ptr` (any alignment); if it
    // lies, the fault is reported by the guard around this copy.
    Ok(report.during(|| std::sync::Arc::from(unsafe { std::slice::from_raw_parts(ptr, len) })))
}

/// Copy one `T` from plugin memory at `ptr` (null: `None`); misaligned data is read with
/// `read_unaligned`.
pub(crate) fn read_value<T: Copy>(report: &CallReport, ptr: *const T) -> Option<T> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: the plugin promises a `T` at `ptr`; a fault is reported by the guard.
    Some(report.during(|| unsafe { ptr.read_unaligned() }))
}

/// Read a NUL-terminated string of at most `cap` bytes (lossy UTF-8) from plugin memory;
/// `None` when no NUL comes within the cap. `ptr` must not be null (checked by callers,
/// which name what is null).
pub(crate) fn read_cstr(report: &CallReport, ptr: *const c_char, cap: usize) -> Option<String> {
    debug_assert!(!ptr.is_null());
    report.during(|| {
        let mut bytes = Vec::new();
        for i in 0..cap {
            // SAFETY: the plugin promises a NUL-terminated string; a byte past its memory
            // faults inside the guard, and the scan stops at the cap.
            let byte = unsafe { ptr.cast::<u8>().add(i).read() };
            if byte == 0 {
                return Some(String::from_utf8_lossy(&bytes).into_owned());
            }
            bytes.push(byte);
        }
        None
    })
}
