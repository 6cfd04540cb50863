//! Return codes and the last error's message.

use core::ffi::{c_char, c_int};
use std::cell::RefCell;
use std::fmt;

/// What a function of the library returns. `DOBC_STATUS_OK` is 0; every other value is an
/// error, and `dobc_last_error` then gives a message naming the argument and what was
/// expected.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DobcStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument that must not be NULL was NULL.
    NullPointer = 1,
    /// A `double` pointer was not aligned to 8 bytes.
    MisalignedPointer = 2,
    /// An array's length is not the one the observer's sizes require.
    WrongLength = 3,
    /// The pair (m, nx) is not one of the compiled sizes (see `dobc_size_supported`).
    UnsupportedSize = 4,
    /// `DobcStrategy::kind` is not a `DobcStrategyKind`.
    UnknownStrategy = 5,
    /// A strategy parameter is out of range (c ≥ 0, δ > 0, ℓ > 0, g ≥ 0, τ > 0, all finite).
    InvalidParameter = 6,
    /// A matrix entry is NaN or infinite.
    NonFiniteEntry = 7,
    /// −L·B is not Hurwitz (checked when L·B is triangular, as the train's diagonal one).
    NotHurwitz = 8,
    /// `Bplus` is not a left inverse of `B` (causal and robust strategies, which use it).
    NotLeftInverse = 9,
    /// `dt` is not a finite number > 0.
    InvalidTimeStep = 10,
    /// The observer was rejected for another reason (the message says which).
    Rejected = 11,
    /// A panic inside the library was caught at the boundary; the handle it happened on is
    /// poisoned.
    Panic = 12,
    /// The handle is poisoned by an earlier panic: only `dobc_observer_reset` and
    /// `dobc_observer_free` accept it.
    Poisoned = 13,
}

/// Every status, in order of value.
const ALL: [DobcStatus; 14] = [
    DobcStatus::Ok,
    DobcStatus::NullPointer,
    DobcStatus::MisalignedPointer,
    DobcStatus::WrongLength,
    DobcStatus::UnsupportedSize,
    DobcStatus::UnknownStrategy,
    DobcStatus::InvalidParameter,
    DobcStatus::NonFiniteEntry,
    DobcStatus::NotHurwitz,
    DobcStatus::NotLeftInverse,
    DobcStatus::InvalidTimeStep,
    DobcStatus::Rejected,
    DobcStatus::Panic,
    DobcStatus::Poisoned,
];

impl DobcStatus {
    /// A short NUL-terminated description (static storage).
    fn text(self) -> &'static [u8] {
        match self {
            Self::Ok => b"ok\0",
            Self::NullPointer => b"a pointer argument was NULL\0",
            Self::MisalignedPointer => b"a double pointer was not 8-byte aligned\0",
            Self::WrongLength => b"an array has the wrong length\0",
            Self::UnsupportedSize => b"unsupported sizes (m, nx)\0",
            Self::UnknownStrategy => b"unknown strategy kind\0",
            Self::InvalidParameter => b"a strategy parameter is out of range\0",
            Self::NonFiniteEntry => b"a matrix entry is NaN or infinite\0",
            Self::NotHurwitz => b"-L*B is not Hurwitz\0",
            Self::NotLeftInverse => b"Bplus*B is not the identity\0",
            Self::InvalidTimeStep => b"dt is not a finite number > 0\0",
            Self::Rejected => b"the observer was rejected\0",
            Self::Panic => b"a panic was caught inside the library\0",
            Self::Poisoned => b"the observer is poisoned by an earlier panic\0",
        }
    }
}

/// An error: its status and a message naming the argument.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Failure {
    pub status: DobcStatus,
    pub message: String,
}

impl Failure {
    pub fn new(status: DobcStatus, message: impl fmt::Display) -> Self {
        Self {
            status,
            message: message.to_string(),
        }
    }

    pub fn null(name: &str) -> Self {
        Self::new(DobcStatus::NullPointer, format_args!("{name} is NULL"))
    }

    pub fn length(name: &str, len: usize, expected: usize) -> Self {
        Self::new(
            DobcStatus::WrongLength,
            format_args!("{name} has length {len}, expected {expected}"),
        )
    }
}

impl From<dobc::ObserverError> for Failure {
    fn from(e: dobc::ObserverError) -> Self {
        use dobc::ObserverError as E;
        let status = match e {
            E::InvalidParameter { .. } => DobcStatus::InvalidParameter,
            E::NonFiniteEntry { .. } => DobcStatus::NonFiniteEntry,
            E::NotHurwitz { .. } => DobcStatus::NotHurwitz,
            E::SliceLength { .. } | E::Dimension { .. } => DobcStatus::WrongLength,
            _ => DobcStatus::Rejected,
        };
        Self::new(status, e)
    }
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Records `f` as this thread's last error and returns its status.
pub(crate) fn fail(f: Failure) -> DobcStatus {
    LAST_ERROR.with(|m| {
        if let Ok(mut m) = m.try_borrow_mut() {
            m.clear();
            m.push_str(&f.message);
        }
    });
    f.status
}

/// Copies this thread's last error message into `buf` (at most `buf_len − 1` bytes and a
/// NUL) and returns the message's full length in bytes without the NUL, as `snprintf` does:
/// a return value `≥ buf_len` means the copy was truncated. `buf` may be NULL when
/// `buf_len` is 0 (to ask for the length). The message is UTF-8; it is empty before the
/// first error and is left as it is by successful calls.
///
/// # Safety
/// `buf` must be NULL or point to `buf_len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dobc_last_error(buf: *mut c_char, buf_len: usize) -> usize {
    std::panic::catch_unwind(|| {
        LAST_ERROR.with(|m| {
            let Ok(m) = m.try_borrow() else { return 0 };
            let bytes = m.as_bytes();
            if !buf.is_null() && buf_len > 0 {
                let n = bytes.len().min(buf_len - 1);
                // SAFETY: the caller gives `buf_len` writable bytes; n + 1 ≤ buf_len.
                unsafe {
                    core::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
                    *buf.add(n) = 0;
                }
            }
            bytes.len()
        })
    })
    .unwrap_or(0)
}

/// A static NUL-terminated description of a status (pass a `DobcStatus`); "unknown status"
/// for any other value. Never NULL.
#[unsafe(no_mangle)]
pub extern "C" fn dobc_status_message(status: c_int) -> *const c_char {
    let text: &'static [u8] = ALL
        .iter()
        .find(|s| **s as c_int == status)
        .map_or(b"unknown status\0", |s| s.text());
    text.as_ptr().cast()
}
