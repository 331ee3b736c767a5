//! The paper's SMC experiment with the water jet, closed on the chip in `f32`: a 10 kHz
//! control loop (SMC on the generated model of models/fcm.toml) around a plant stepped on
//! the chip (RK4 on the generated forward dynamics), for the paper's 10 s.
//!
//! Reports over semihosting, one record of `key=value` fields per line (printed by
//! scripts/firmware.sh, parsed by tests/firmware.rs):
//!
//! * `result`/`bits`: max |error| per joint, peak |tau| per joint, final state (and their
//!   exact `f32` bits, to compare with the host bit for bit);
//! * `cost`: instructions per phase of a control period, counted with SysTick under QEMU
//!   `-icount shift=0` (one instruction = 1 ns of virtual time; the ratio of instructions to
//!   SysTick ticks is calibrated on a loop of known length first);
//! * `micro_insn`: instructions of single soft-float operations and libm calls;
//! * `stack`: peak stack of the SMC alone, of one control step and of one plant step
//!   (stack painting).
//!
//! Then exits QEMU with semihosting `EXIT_SUCCESS` (or `EXIT_FAILURE` on a failed check).
#![no_std]
#![no_main]

mod experiment;

use core::hint::black_box;
use core::ptr::read_volatile;

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

use experiment::{Phase, Probe, State, PHASES};
use fcm_runtime::control::{Desired, Smc};

/// Control steps to run: the paper's 10 s, or 1 s with the `short` feature.
const STEPS: u32 = if cfg!(feature = "short") {
    experiment::CONTROL_HZ
} else {
    experiment::FULL_STEPS
};

/// The target triple this was built for (set by build.rs).
const TARGET: &str = env!("FCM_FW_TARGET");

/// SysTick's counter is 24 bits wide and counts down.
const SYST_MASK: u32 = 0x00FF_FFFF;

/// Reads SysTick's current value.
#[inline(always)]
fn now() -> u32 {
    SYST::get_current()
}

/// Ticks elapsed from `start` to `end` (SysTick counts down, modulo 2^24).
#[inline(always)]
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & SYST_MASK
}

/// Accumulates SysTick ticks per [`Phase`] of every control period.
struct SysTickProbe {
    last: u32,
    ticks: [u64; PHASES],
    min: [u32; PHASES],
    max: [u32; PHASES],
}

impl SysTickProbe {
    fn new() -> Self {
        SysTickProbe {
            last: now(),
            ticks: [0; PHASES],
            min: [u32::MAX; PHASES],
            max: [0; PHASES],
        }
    }
}

impl Probe for SysTickProbe {
    #[inline(always)]
    fn mark(&mut self, phase: Option<Phase>) {
        let t = now();
        if let Some(p) = phase {
            let d = elapsed(self.last, t);
            let p = p as usize;
            self.ticks[p] += u64::from(d);
            self.min[p] = self.min[p].min(d);
            self.max[p] = self.max[p].max(d);
        }
        self.last = now();
    }
}

/// Runs `n` iterations of exactly two instructions (`subs`, `bne`), for calibration.
#[inline(never)]
fn known_loop(n: u32) {
    // SAFETY: a register-only countdown loop; touches no memory and no stack.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, {0}, #1",
            "bne 2b",
            inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

/// Ticks taken by `f`, run `n` times.
#[inline(never)]
fn ticks_of(n: u32, mut f: impl FnMut()) -> u32 {
    let t0 = now();
    for _ in 0..n {
        f();
    }
    elapsed(t0, now())
}

/// The pattern of stack painting.
const PAINT: u32 = 0xC0DE_F00D;
/// How much stack below the caller is painted.
const PAINT_BYTES: usize = 8 * 1024;

/// Paints `PAINT_BYTES` below the current stack pointer; returns the lowest address.
///
/// In assembly, so that no stack frame of the painter itself lies in the painted region.
#[inline(always)]
fn paint_stack() -> usize {
    let bottom: usize;
    // SAFETY: below the stack pointer nothing is live (no interrupts are enabled), and the
    // RAM is 128 KiB, far more than this program's stack plus `PAINT_BYTES` and statics.
    unsafe {
        core::arch::asm!(
            "mov {b}, sp",
            "sub {b}, {b}, {n}",
            "mov {a}, {b}",
            "mov {t}, sp",
            "2:",
            "str {p}, [{a}], #4",
            "cmp {a}, {t}",
            "blo 2b",
            b = out(reg) bottom,
            a = out(reg) _,
            t = out(reg) _,
            n = in(reg) PAINT_BYTES,
            p = in(reg) PAINT,
            options(nostack),
        );
    }
    bottom
}

/// Bytes of stack used below `sp` since `paint_stack` painted from `bottom` up.
fn stack_used(bottom: usize, sp: usize) -> usize {
    let mut a = bottom;
    // SAFETY: reads the region `paint_stack` painted, below the caller's stack pointer.
    while a < sp && unsafe { read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    sp - a
}

/// One control step on the measured state: trajectory, known jet torque, SMC.
#[inline(never)]
fn one_control_step(law: &Smc<f32, 2>, t: f32, x: &State<f32>) -> [f32; 2] {
    experiment::control_step(law, t, x, &mut ()).0
}

/// The SMC law alone on the generated model (`inverse_dynamics` + Eq. 12-16): what the
/// firmware of the paper's controller runs per step besides its trajectory and sensors.
#[inline(never)]
fn one_smc(law: &Smc<f32, 2>, x: &State<f32>, des: &Desired<f32, 2>, ext: &[f32; 2]) -> [f32; 2] {
    let q = [x[0], x[1]];
    let qd = [x[2], x[3]];
    law.torque(&fcm_runtime::model::Model, &q, &qd, des, ext).tau
}

/// One control period of the plant (RK4 on the generated forward dynamics and jet torque).
#[inline(never)]
fn one_plant_step(t: f32, x: &State<f32>, tau: &[f32; 2]) -> State<f32> {
    let mut ok = true;
    experiment::plant_step(t, x, tau, 1.0 / experiment::CONTROL_HZ as f32, &mut ok)
}

/// Peak stack, in bytes, of `f` called from here.
#[inline(never)]
fn peak_stack(f: impl FnOnce()) -> usize {
    let bottom = paint_stack();
    let sp = cortex_m::register::msp::read() as usize;
    f();
    stack_used(bottom, sp)
}

fn fmt2(v: [f32; 2]) -> [u32; 2] {
    v.map(f32::to_bits)
}

#[entry]
fn main() -> ! {
    // SAFETY: the only user of the core peripherals, before anything else runs.
    let mut cp = unsafe { cortex_m::Peripherals::steal() };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(SYST_MASK);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();

    hprintln!(
        "fcm-firmware target={} steps={} control_hz={} substeps={} duration_s={}",
        TARGET,
        STEPS,
        experiment::CONTROL_HZ,
        experiment::SUBSTEPS,
        STEPS as f32 / experiment::CONTROL_HZ as f32
    );

    // ---- calibration: instructions per SysTick tick (40 expected: 25 MHz at 1 GHz) ------
    const CAL: u32 = 1 << 20;
    let cal_ticks = {
        let t0 = now();
        known_loop(CAL);
        elapsed(t0, now())
    };
    let insn_per_tick = (2 * CAL) as f32 / cal_ticks as f32;
    // the probe's own cost: two marks with nothing between
    let overhead = {
        let mut p = SysTickProbe::new();
        for _ in 0..1000 {
            p.mark(None);
            p.mark(Some(Phase::Trajectory));
        }
        p.ticks[0] as f32 * insn_per_tick / 1000.0
    };
    hprintln!(
        "calibration insn_per_tick={} probe_overhead_insn={}",
        insn_per_tick,
        overhead
    );

    // ---- single operations, 1024 calls each, minus the loop's own cost ------------------
    const N: u32 = 1024;
    let per_call =
        |ticks: u32, base: u32| (ticks.saturating_sub(base)) as f32 * insn_per_tick / N as f32;
    let (a, b) = (0.1_f32, 31.0_f32);
    let base = ticks_of(N, || {
        black_box(black_box(a));
        black_box(black_box(b));
    });
    let fadd = ticks_of(N, || {
        black_box(black_box(a) + black_box(b));
    });
    let fmul = ticks_of(N, || {
        black_box(black_box(a) * black_box(b));
    });
    let fdiv = ticks_of(N, || {
        black_box(black_box(a) / black_box(b));
    });
    let dadd = ticks_of(N, || {
        black_box(f64::from(black_box(a)) + f64::from(black_box(b)));
    });
    let dmul = ticks_of(N, || {
        black_box(f64::from(black_box(a)) * f64::from(black_box(b)));
    });
    let sqrtf = ticks_of(N, || {
        black_box(libm::sqrtf(black_box(b)));
        black_box(black_box(a));
    });
    let sincos_small = ticks_of(N, || {
        black_box(libm::sincosf(black_box(a)));
        black_box(black_box(b));
    });
    let sincos_large = ticks_of(N, || {
        black_box(libm::sincosf(black_box(b)));
        black_box(black_box(a));
    });
    let sin_small = ticks_of(N, || {
        black_box(libm::sinf(black_box(a)));
        black_box(black_box(b));
    });
    let fcm_small = ticks_of(N, || {
        black_box(fcm_runtime::trig::sin_cos(black_box(a)));
        black_box(black_box(b));
    });
    let fcm_large = ticks_of(N, || {
        black_box(fcm_runtime::trig::sin_cos(black_box(b)));
        black_box(black_box(a));
    });
    hprintln!(
        "micro_insn fadd={} fmul={} fdiv={} dadd={} dmul={} sqrtf={} sincosf_0.1={} sincosf_31={} sinf_0.1={} fcm_sin_cos_0.1={} fcm_sin_cos_31={}",
        per_call(fadd, base),
        per_call(fmul, base),
        per_call(fdiv, base),
        per_call(dadd, base),
        per_call(dmul, base),
        per_call(sqrtf, base),
        per_call(sincos_small, base),
        per_call(sincos_large, base),
        per_call(sin_small, base),
        per_call(fcm_small, base),
        per_call(fcm_large, base)
    );

    // ---- peak stack of one control step and one plant step (stack painting) -------------
    let x0 = experiment::initial_state::<f32>();
    let t = black_box(3.3_f32);
    let mut tau = [0.0_f32; 2];
    let law = experiment::law::<f32>();
    let control_stack =
        peak_stack(|| tau = one_control_step(black_box(&law), black_box(t), black_box(&x0)));
    let des = experiment::desired(t);
    let ext = experiment::jet_torque(&[x0[0], x0[1]]);
    let smc_stack = peak_stack(|| {
        tau = one_smc(
            black_box(&law),
            black_box(&x0),
            black_box(&des),
            black_box(&ext),
        )
    });
    let mut x1 = x0;
    let plant_stack = peak_stack(|| x1 = one_plant_step(black_box(t), black_box(&x0), &tau));
    black_box((tau, x1));
    hprintln!(
        "stack smc_bytes={} control_step_bytes={} plant_step_bytes={}",
        smc_stack,
        control_stack,
        plant_stack
    );

    // ---- the experiment ----------------------------------------------------------------
    let mut probe = SysTickProbe::new();
    let s = experiment::run::<f32>(STEPS, &mut probe);
    let deg = 180.0 / core::f32::consts::PI;
    hprintln!(
        "result max_err_deg={},{} peak_tau_nm={},{} ok={}",
        s.max_abs_error[0] * deg,
        s.max_abs_error[1] * deg,
        s.peak_abs_tau[0],
        s.peak_abs_tau[1],
        s.ok
    );
    let [e0, e1] = fmt2(s.max_abs_error);
    let [t0, t1] = fmt2(s.peak_abs_tau);
    let f = s.final_state.map(f32::to_bits);
    hprintln!(
        "bits max_err_rad={:#010x},{:#010x} peak_tau_nm={:#010x},{:#010x} final_state={:#010x},{:#010x},{:#010x},{:#010x}",
        e0, e1, t0, t1, f[0], f[1], f[2], f[3]
    );
    let names = ["trajectory", "jet_torque", "smc", "plant"];
    let mut total = 0.0_f32;
    for (i, name) in names.iter().enumerate() {
        // subtract the probe's own cost; min/max are single samples, quantised to one tick
        let mean = probe.ticks[i] as f32 * insn_per_tick / STEPS as f32 - overhead;
        total += mean;
        hprintln!(
            "cost phase={} mean_insn={} min_insn={} max_insn={}",
            name,
            mean,
            probe.min[i] as f32 * insn_per_tick - overhead,
            probe.max[i] as f32 * insn_per_tick - overhead
        );
    }
    hprintln!("cost phase=period_total mean_insn={}", total);

    let pass = s.ok && s.max_abs_error.iter().all(|e| e.is_finite());
    hprintln!("done pass={}", pass);
    debug::exit(if pass {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// Any panic: report it and exit QEMU with failure.
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("panic {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
