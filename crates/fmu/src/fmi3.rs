//! The FMI 3.0 C functions, written by hand (docs/fmu.md#why-by-hand).
//!
//! Every function of the standard's `fmi3Functions.h` is exported, since importers look them
//! all up when they load the binary. The co-simulation subset that this FMU implements
//! converts its arguments and calls [`Instance`]; the rest (Model Exchange, Scheduled
//! Execution, clocks, FMU state, derivatives, the other variable types) log why and return
//! fmi3Error, except Get/Set of a type with no variables and an empty list, which is fmi3OK. No
//! panic crosses the boundary: it is caught and reported as fmi3Fatal. Null pointers and
//! counts that do not match are refused.

use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use crate::instance::{Instance, Refusal, Status};
use crate::resources;

type Fmi3Status = i32;
type Vr = u32;
type LogMessage =
    Option<unsafe extern "C" fn(*mut c_void, Fmi3Status, *const c_char, *const c_char)>;

const OK: Fmi3Status = Status::Ok as i32;
const ERROR: Fmi3Status = Status::Error as i32;
const FATAL: Fmi3Status = Status::Fatal as i32;

/// What fmi3Instance points at.
struct Handle {
    env: *mut c_void,
    log: LogMessage,
    logging: bool,
    /// None after a caught panic (every later call is refused).
    inner: Option<Instance>,
}

impl Handle {
    fn log(&self, status: Fmi3Status, message: &str) {
        if !self.logging {
            return;
        }
        if let Some(f) = self.log {
            let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
            let category = c"logStatusError";
            // SAFETY: the importer's callback with its own environment and NUL-terminated
            // strings that live across the call.
            unsafe { f(self.env, status, category.as_ptr(), msg.as_ptr()) };
        }
    }
}

/// Runs `f` on the instance behind `instance`, mapping refusals to fmi3Error and panics to
/// fmi3Fatal.
fn with(
    instance: *mut c_void,
    what: &str,
    f: impl FnOnce(&mut Instance) -> Result<(), Refusal>,
) -> Fmi3Status {
    if instance.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi3Instance is a Handle made by fmi3InstantiateCoSimulation and not
    // yet freed (the importer's side of the contract); instances are not shared between threads.
    let h = unsafe { &mut *(instance as *mut Handle) };
    let Some(inst) = h.inner.as_mut() else {
        h.log(
            ERROR,
            &format!("{what}: the instance failed earlier (fmi3Fatal)"),
        );
        return ERROR;
    };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(())) => OK,
        Ok(Err(m)) => {
            h.log(ERROR, &m);
            ERROR
        }
        Err(_) => {
            h.inner = None;
            h.log(
                FATAL,
                &format!("{what}: internal error (panic); the instance is unusable"),
            );
            FATAL
        }
    }
}

/// A slice from a C array, refusing null with a non-zero length.
///
/// # Safety
/// `p` points at `n` valid `T`s when not null.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Refusal> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what}: null array of {n} entries"));
    }
    // SAFETY: the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// As [`slice`], mutable.
///
/// # Safety
/// `p` points at `n` writable `T`s when not null.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Refusal> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what}: null array of {n} entries"));
    }
    // SAFETY: the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `p` is null or a NUL-terminated string.
unsafe fn string(p: *const c_char) -> Option<String> {
    // SAFETY: the caller's contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// fmi3GetVersion: "3.0".
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// fmi3SetDebugLogging: switches the log on or off (categories are not told apart).
///
/// # Safety
/// `instance` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> Fmi3Status {
    if instance.is_null() {
        return ERROR;
    }
    // SAFETY: see `with`.
    let h = unsafe { &mut *(instance as *mut Handle) };
    h.logging = logging_on;
    OK
}

/// fmi3InstantiateCoSimulation: loads `resources/`, prepares the scenario with the exported K
/// (no LMI solved) and builds the controller. Null on any failure, logged when `loggingOn`.
///
/// # Safety
/// The strings are null or NUL-terminated; `logMessage` is null or a valid callback.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    _instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const Vr,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let mut h = Box::new(Handle {
        env: instance_environment,
        log: log_message,
        logging: logging_on,
        inner: None,
    });
    // SAFETY: the caller's contract.
    let (token, dir) = unsafe { (string(instantiation_token), string(resource_path)) };
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, Refusal> {
        if event_mode_used {
            return Err(
                "eventModeUsed = true: this FMU has no Event Mode (hasEventMode=\"false\")".into(),
            );
        }
        let dir = dir.ok_or("resourcePath is null: the FMU needs its resources/ directory")?;
        let loaded = resources::load(&PathBuf::from(dir))?;
        let expected = &loaded.controller.instantiation_token;
        if token.as_deref() != Some(expected.as_str()) {
            return Err(format!(
                "instantiationToken {token:?} is not this FMU's ({expected}): the model \
                 description and the resources do not belong together"
            ));
        }
        Instance::new(loaded)
    }));
    match made {
        Ok(Ok(inst)) => {
            h.inner = Some(inst);
            Box::into_raw(h) as *mut c_void
        }
        Ok(Err(m)) => {
            h.log(ERROR, &format!("fmi3InstantiateCoSimulation: {m}"));
            std::ptr::null_mut()
        }
        Err(_) => {
            h.log(FATAL, "fmi3InstantiateCoSimulation: internal error (panic)");
            std::ptr::null_mut()
        }
    }
}

/// fmi3FreeInstance.
///
/// # Safety
/// `instance` is null or a live instance, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if instance.is_null() {
        return;
    }
    // SAFETY: made by Box::into_raw in fmi3InstantiateCoSimulation, freed once.
    let h = unsafe { Box::from_raw(instance as *mut Handle) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(h)));
}

/// fmi3EnterInitializationMode (the tolerance and stop time are not used).
///
/// # Safety
/// `instance` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Fmi3Status {
    with(instance, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization(start_time)
    })
}

/// fmi3ExitInitializationMode.
///
/// # Safety
/// `instance` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> Fmi3Status {
    with(
        instance,
        "fmi3ExitInitializationMode",
        Instance::exit_initialization,
    )
}

/// fmi3Terminate.
///
/// # Safety
/// `instance` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> Fmi3Status {
    with(instance, "fmi3Terminate", Instance::terminate)
}

/// fmi3Reset.
///
/// # Safety
/// `instance` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> Fmi3Status {
    with(instance, "fmi3Reset", Instance::reset)
}

/// fmi3GetFloat64 and fmi3SetFloat64: the checks both make, then `f` with the value references.
/// Refused: a null array with entries, and as many values as value references not given (every
/// variable is a scalar). `f` gets the references and makes the values' slice itself (mutable
/// for Get, shared for Set).
///
/// # Safety
/// `vrs` is null or points at `nvr` value references.
unsafe fn float64(
    instance: *mut c_void,
    what: &'static str,
    vrs: *const Vr,
    nvr: usize,
    n_values: usize,
    f: impl FnOnce(&mut Instance, &[Vr]) -> Result<(), Refusal>,
) -> Fmi3Status {
    with(instance, what, |i| {
        if nvr != n_values {
            return Err(format!(
                "{what}: {nvr} value references and {n_values} values (all variables are scalars)"
            ));
        }
        // SAFETY: the caller's contract.
        let vrs = unsafe { slice(vrs, nvr, what)? };
        f(i, vrs)
    })
}

/// fmi3GetFloat64.
///
/// # Safety
/// `instance` is null or a live instance; the arrays hold `nvr` and `n_values` entries.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vrs: *const Vr,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: the caller's contract.
    unsafe {
        float64(instance, "fmi3GetFloat64", vrs, nvr, n_values, |i, vrs| {
            i.get(vrs, slice_mut(values, n_values, "fmi3GetFloat64 values")?)
        })
    }
}

/// fmi3SetFloat64.
///
/// # Safety
/// `instance` is null or a live instance; the arrays hold `nvr` and `n_values` entries.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vrs: *const Vr,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: the caller's contract.
    unsafe {
        float64(instance, "fmi3SetFloat64", vrs, nvr, n_values, |i, vrs| {
            i.set(vrs, slice(values, n_values, "fmi3SetFloat64 values")?)
        })
    }
}

/// fmi3DoStep: one controller period (see [`Instance::do_step`]); never returns early,
/// never asks for event handling or termination.
///
/// # Safety
/// `instance` is null or a live instance; the out-pointers are null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with(instance, "fmi3DoStep", |i| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return Err("fmi3DoStep: a null output argument".into());
        }
        let t = i.do_step(current_communication_point, communication_step_size)?;
        // SAFETY: checked non-null; the caller's contract makes them writable.
        unsafe {
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            *last_successful_time = t;
        }
        Ok(())
    })
}

/// The functions this FMU does not provide: each logs that and returns fmi3Error.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: not provided by this FMU (fmi3Error).")]
        ///
        /// # Safety
        /// `instance` is null or a live instance.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: *mut c_void, $(_: $ty),*) -> Fmi3Status {
            with(instance, stringify!($name), |_| {
                Err(concat!(stringify!($name), " is not provided by this FMU (co-simulation of Float64 variables only, see docs/fmu.md)").into())
            })
        }
    )*};
}

/// Get/Set of a variable type that has no variables here: fmi3OK for an empty list, fmi3Error
/// otherwise.
macro_rules! no_variables {
    ($($name:ident($vr:ident, $nvr:ident $(, $arg:ident: $ty:ty)*);)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: this FMU has no variable of that type.")]
        ///
        /// # Safety
        /// `instance` is null or a live instance.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: *mut c_void, $vr: *const Vr, $nvr: usize $(, _: $ty)*) -> Fmi3Status {
            with(instance, stringify!($name), |_| {
                if $nvr == 0 {
                    Ok(())
                } else {
                    // SAFETY: the caller's contract (nvr entries).
                    let first = unsafe { slice($vr, $nvr, stringify!($name))? }[0];
                    Err(format!(concat!(stringify!($name), ": unknown value reference {} (every variable is Float64)"), first))
                }
            })
        }
    )*};
}

no_variables! {
    fmi3GetFloat32(vr, nvr, v: *mut f32, n: usize);
    fmi3GetInt8(vr, nvr, v: *mut i8, n: usize);
    fmi3GetUInt8(vr, nvr, v: *mut u8, n: usize);
    fmi3GetInt16(vr, nvr, v: *mut i16, n: usize);
    fmi3GetUInt16(vr, nvr, v: *mut u16, n: usize);
    fmi3GetInt32(vr, nvr, v: *mut i32, n: usize);
    fmi3GetUInt32(vr, nvr, v: *mut u32, n: usize);
    fmi3GetInt64(vr, nvr, v: *mut i64, n: usize);
    fmi3GetUInt64(vr, nvr, v: *mut u64, n: usize);
    fmi3GetBoolean(vr, nvr, v: *mut bool, n: usize);
    fmi3GetString(vr, nvr, v: *mut *const c_char, n: usize);
    fmi3GetBinary(vr, nvr, s: *mut usize, v: *mut *const u8, n: usize);
    fmi3GetClock(vr, nvr, v: *mut bool);
    fmi3SetFloat32(vr, nvr, v: *const f32, n: usize);
    fmi3SetInt8(vr, nvr, v: *const i8, n: usize);
    fmi3SetUInt8(vr, nvr, v: *const u8, n: usize);
    fmi3SetInt16(vr, nvr, v: *const i16, n: usize);
    fmi3SetUInt16(vr, nvr, v: *const u16, n: usize);
    fmi3SetInt32(vr, nvr, v: *const i32, n: usize);
    fmi3SetUInt32(vr, nvr, v: *const u32, n: usize);
    fmi3SetInt64(vr, nvr, v: *const i64, n: usize);
    fmi3SetUInt64(vr, nvr, v: *const u64, n: usize);
    fmi3SetBoolean(vr, nvr, v: *const bool, n: usize);
    fmi3SetString(vr, nvr, v: *const *const c_char, n: usize);
    fmi3SetBinary(vr, nvr, s: *const usize, v: *const *const u8, n: usize);
    fmi3SetClock(vr, nvr, v: *const bool);
}

unsupported! {
    fmi3EnterEventMode();
    fmi3EnterStepMode();
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetNumberOfVariableDependencies(vr: Vr, n: *mut usize);
    fmi3GetVariableDependencies(dependent: Vr, ei: *mut usize, ind: *mut Vr, eii: *mut usize, kinds: *mut i32, n: usize);
    fmi3GetFMUState(state: *mut *mut c_void);
    fmi3SetFMUState(state: *mut c_void);
    fmi3FreeFMUState(state: *mut *mut c_void);
    fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize);
    fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize);
    fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void);
    fmi3GetDirectionalDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, seed: *const f64, ns: usize, s: *mut f64, nse: usize);
    fmi3GetAdjointDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, seed: *const f64, ns: usize, s: *mut f64, nse: usize);
    fmi3GetIntervalDecimal(vr: *const Vr, nvr: usize, iv: *mut f64, q: *mut i32);
    fmi3GetIntervalFraction(vr: *const Vr, nvr: usize, c: *mut u64, r: *mut u64, q: *mut i32);
    fmi3GetShiftDecimal(vr: *const Vr, nvr: usize, s: *mut f64);
    fmi3GetShiftFraction(vr: *const Vr, nvr: usize, c: *mut u64, r: *mut u64);
    fmi3SetIntervalDecimal(vr: *const Vr, nvr: usize, iv: *const f64);
    fmi3SetIntervalFraction(vr: *const Vr, nvr: usize, c: *const u64, r: *const u64);
    fmi3SetShiftDecimal(vr: *const Vr, nvr: usize, s: *const f64);
    fmi3SetShiftFraction(vr: *const Vr, nvr: usize, c: *const u64, r: *const u64);
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64);
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(no_set: bool, enter: *mut bool, term: *mut bool);
    fmi3SetTime(t: f64);
    fmi3SetContinuousStates(x: *const f64, n: usize);
    fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize);
    fmi3GetEventIndicators(z: *mut f64, n: usize);
    fmi3GetContinuousStates(x: *mut f64, n: usize);
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize);
    fmi3GetNumberOfEventIndicators(n: *mut usize);
    fmi3GetNumberOfContinuousStates(n: *mut usize);
    fmi3GetOutputDerivatives(vr: *const Vr, nvr: usize, orders: *const i32, v: *mut f64, n: usize);
    fmi3ActivateModelPartition(clock: Vr, t: f64);
}

/// fmi3InstantiateModelExchange: not provided (co-simulation only); null.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _instance_environment: *mut c_void,
    _log_message: LogMessage,
) -> *mut c_void {
    std::ptr::null_mut()
}

/// fmi3InstantiateScheduledExecution: not provided (co-simulation only); null.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _instance_environment: *mut c_void,
    _log_message: LogMessage,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> *mut c_void {
    std::ptr::null_mut()
}
