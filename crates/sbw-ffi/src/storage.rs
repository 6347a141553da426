//! Caller-provided storage: the opaque, aligned byte blocks a C caller
//! declares (statically, on its stack, in a pool) and the checks made on
//! them — NULL, alignment, size, and a per-type tag that says the block
//! holds an initialised object of that type.
//!
//! A block is a `Slot`: the tag, then the sbw-core object. The tag is
//! written last by `init` and cleared first when `init` fails, so a zeroed
//! or half-initialised block is never stepped. Its cost per step is one
//! load and one compare (with the NULL and alignment checks, about six
//! instructions on the Cortex-M4; the firmware example measures it).

use core::mem::{align_of, size_of};

use crate::status::SbwStatus;

/// Tag value of an initialised block, one per object type, so that a block
/// of one type handed to another type's functions is
/// `SBW_STATUS_NOT_INITIALISED`, not a reinterpretation.
#[derive(Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub(crate) enum Tag {
    OpenLoopF32 = 0x5342_0101,
    TorqueF32 = 0x5342_0102,
    PositionF32 = 0x5342_0103,
    SwitchableF32 = 0x5342_0104,
    LimitCycleF32 = 0x5342_0105,
    #[cfg(feature = "f64")]
    OpenLoopF64 = 0x5342_0201,
    #[cfg(feature = "f64")]
    TorqueF64 = 0x5342_0202,
    #[cfg(feature = "f64")]
    PositionF64 = 0x5342_0203,
    #[cfg(feature = "f64")]
    SwitchableF64 = 0x5342_0204,
    #[cfg(feature = "f64")]
    LimitCycleF64 = 0x5342_0205,
}

/// What a storage block holds once initialised.
#[repr(C)]
pub(crate) struct Slot<C> {
    tag: u32,
    obj: C,
}

/// The storage alignment of every block type: 8, that of `f64` (the
/// largest alignment of any sbw-core object, on both the host and the
/// Cortex-M).
pub const SBW_STORAGE_ALIGN: usize = 8;

/// Compile-time: a block of `size` bytes aligned to `SBW_STORAGE_ALIGN`
/// holds a `Slot<C>`.
pub(crate) const fn fits<C>(size: usize) -> bool {
    size_of::<Slot<C>>() <= size && align_of::<Slot<C>>() <= SBW_STORAGE_ALIGN
}

/// Aligned to the documented `SBW_STORAGE_ALIGN` (not only to what the
/// object needs, 4 for the f32 objects): one contract for every block, so
/// a block that works for one type works for all.
#[inline(always)]
fn aligned(p: *const u8) -> bool {
    p.addr() & (SBW_STORAGE_ALIGN - 1) == 0
}

/// Build a `C` with `make` and move it into `storage` (`size` bytes).
///
/// # Safety
/// `storage` is NULL or points to `size` writable bytes the caller owns
/// and nothing else references during the call.
pub(crate) unsafe fn init<C, E>(
    storage: *mut u8,
    size: usize,
    tag: Tag,
    make: impl FnOnce() -> Result<C, E>,
) -> Result<(), Result<SbwStatus, E>> {
    let slot = storage.cast::<Slot<C>>();
    if slot.is_null() {
        return Err(Ok(SbwStatus::NullPointer));
    }
    if !aligned(storage) {
        return Err(Ok(SbwStatus::Misaligned));
    }
    if size < size_of::<Slot<C>>() {
        return Err(Ok(SbwStatus::StorageTooSmall));
    }
    // SAFETY: non-null, aligned to 8 (so for `Slot<C>`, `fits`) and at least its size (checked
    // above), owned by the caller; the tag is cleared first so a failing
    // `make` leaves the block uninitialised.
    unsafe { core::ptr::addr_of_mut!((*slot).tag).write(0) };
    let obj = make().map_err(Err)?;
    // SAFETY: as above; `obj` is moved in (the old contents are plain bytes
    // with nothing to drop: every sbw-core object is `Copy`).
    unsafe {
        core::ptr::addr_of_mut!((*slot).obj).write(obj);
        core::ptr::addr_of_mut!((*slot).tag).write(tag as u32);
    }
    Ok(())
}

/// The object in an initialised block.
///
/// # Safety
/// `storage` is NULL or points to a block of at least `size_of::<Slot<C>>()`
/// bytes; when its tag reads `tag` it was initialised by [`init`] for the
/// same `C`, and nothing else references it during the borrow.
#[inline(always)]
pub(crate) unsafe fn get<'a, C>(storage: *mut u8, tag: Tag) -> Result<&'a mut C, SbwStatus> {
    let slot = storage.cast::<Slot<C>>();
    if slot.is_null() {
        return Err(SbwStatus::NullPointer);
    }
    if !aligned(storage) {
        return Err(SbwStatus::Misaligned);
    }
    // SAFETY: non-null and aligned to 8, which `fits` checks is enough for
    // `Slot<C>`, and the block holds at least a `Slot<C>` (the caller's
    // contract). The tag is read through the raw pointer, before any
    // reference exists: an uninitialised block's object bytes may not be a
    // valid `C` (a `bool`, an enum), so no `&Slot<C>` is made of it.
    let tag_now = unsafe { core::ptr::addr_of!((*slot).tag).read() };
    if tag_now != tag as u32 {
        return Err(SbwStatus::NotInitialised);
    }
    // SAFETY: the tag says `init` wrote a valid `C` here; the caller's
    // contract makes this the only reference during the borrow.
    Ok(unsafe { &mut *core::ptr::addr_of_mut!((*slot).obj) })
}

/// The object in an initialised block, shared.
///
/// # Safety
/// As [`get`], for a shared borrow.
#[inline(always)]
pub(crate) unsafe fn get_ref<'a, C>(storage: *const u8, tag: Tag) -> Result<&'a C, SbwStatus> {
    // SAFETY: forwarded; the `&mut` is immediately downgraded and the
    // object is only read.
    unsafe { get::<C>(storage.cast_mut(), tag).map(|c| &*c) }
}

/// Write `v` through an out-pointer, or `SBW_STATUS_NULL_POINTER`.
#[inline(always)]
pub(crate) fn put<T>(out: *mut T, v: T) -> SbwStatus {
    if out.is_null() {
        return SbwStatus::NullPointer;
    }
    if !out.is_aligned() {
        return SbwStatus::Misaligned;
    }
    // SAFETY: non-null and aligned; the caller owns what it points to.
    unsafe { out.write(v) };
    SbwStatus::Ok
}
