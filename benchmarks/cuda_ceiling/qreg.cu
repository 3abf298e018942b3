// The ceiling of the design (issue 19): a hand-written CUDA C++ kernel of the q-model's REG scheme.
//
// Scene: N = 2 legs, uniform q (q_0 = u, one draw per grain), periodic sides, W columns, no overload,
// histogram of u = w/<w>_d at the bottom depth only.  One thread per realisation, the row in registers
// (every column index a compile-time constant: the loops over columns are unrolled), Philox4x32-10 keyed
// exactly as grainstress does (grainstress/formulae/philox.py, uniform.py; models/q/numpy.py):
//   key = (seed, realisation), counter = (column block c = i / K, row t, draw 0, stream 0),
//   one call per K = 4 columns (float32: column i takes word i % 4) or K = 2 (float64: words 2(i % 2),
//   2(i % 2) + 1 as (hi, lo)); u32 = (word >> 9 + 1/2) 2^-23, u64 = ((hi >> 12) 2^32 + lo + 1/2) 2^-52.
// Row t (0-based, parity t % 2) splits each parent's w into T0 = q w and T1 = w - T0 (the last leg takes
// the remainder); child j of row t+1 is (w_g + T0[j - off0]) + T1[j - off1] with off0 = -1 + t % 2,
// off1 = off0 + 1 (grainstress/formulae/lattice.py), summed in that order as the NumPy reference does.
// The emission is in place, parents in increasing column order, as models/q/warp/register.py does.
// Products are rounded on their own (no FMA contraction of w - q w): the same bits as NumPy.
//
// The same source compiles as host C++ (g++ -x c++, no CUDA): qc_host_* run the identical
// per-realisation code on the CPU, which is how the keying and indexing are tested without a GPU
// (benchmarks/cuda_ceiling/check.py).  nvcc builds add qc_gpu_* (kernel launch + timing by CUDA events).
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <stdio.h>

#ifdef __CUDACC__
#include <cuda_runtime.h>
#define HD __host__ __device__ __forceinline__
#else
#define HD inline
#endif

#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u

HD uint32_t mulhi32(uint32_t a, uint32_t b) {
#ifdef __CUDA_ARCH__
  return __umulhi(a, b);
#else
  return (uint32_t)(((uint64_t)a * (uint64_t)b) >> 32);
#endif
}

template <int ROUNDS>
HD void philox(uint32_t c[4], uint32_t k0, uint32_t k1) {
#pragma unroll
  for (int i = 0; i < ROUNDS; ++i) {
    if (i > 0) { k0 += PHILOX_W0; k1 += PHILOX_W1; }
    uint32_t hi0 = mulhi32(PHILOX_M0, c[0]), lo0 = PHILOX_M0 * c[0];
    uint32_t hi1 = mulhi32(PHILOX_M1, c[2]), lo1 = PHILOX_M1 * c[2];
    uint32_t n0 = hi1 ^ c[1] ^ k0, n2 = hi0 ^ c[3] ^ k1;
    c[0] = n0; c[1] = lo1; c[2] = n2; c[3] = lo0;
  }
}

// the uniforms and the rounded product, per precision
template <typename real> struct Prec;
template <> struct Prec<float> {
  enum { K = 4 };
  static HD float u(const uint32_t m[4], int s) {
    return ((float)(m[s] >> 9) + 0.5f) * 1.1920928955078125e-07f;
  }
  static HD float mul(float a, float b) {
#ifdef __CUDA_ARCH__
    return __fmul_rn(a, b);
#else
    return a * b;
#endif
  }
};
template <> struct Prec<double> {
  enum { K = 2 };
  static HD double u(const uint32_t m[4], int s) {
    uint64_t v = ((uint64_t)(m[2 * s] >> 12) << 32) | (uint64_t)m[2 * s + 1];
    return ((double)v + 0.5) * 2.220446049250313e-16;
  }
  static HD double mul(double a, double b) {
#ifdef __CUDA_ARCH__
    return __dmul_rn(a, b);
#else
    return a * b;
#endif
  }
};

// One row t -> t+1 in place; ODD = t % 2 (a compile-time constant: two bodies, constant offsets).
template <typename real, int W, int ODD, int ROUNDS>
HD void row(real x[W], uint32_t seed, uint32_t r, uint32_t t, real wg) {
  typedef Prec<real> P;
  const int K = P::K;
  uint32_t m[4];
  real T0_first = 0, T1_prev = 0;
#pragma unroll
  for (int p = 0; p < W; ++p) {
    if (p % K == 0) {
      m[0] = (uint32_t)(p / K); m[1] = t; m[2] = 0u; m[3] = 0u;   // counter (block, row, draw 0, stream 0)
      philox<ROUNDS>(m, seed, r);                                   // key (seed, realisation)
    }
    real w = x[p];
    real q = P::u(m, p % K);        // uniform2_fraction: q_0 = u
    real T0 = P::mul(q, w);         // leg_amount
    real T1 = w - T0;               // last_leg_amount
    if (p == 0) {
      T0_first = T0;
    } else if (ODD) {               // off0 = 0: child p = (w_g + T0[p]) + T1[p-1]
      x[p] = (wg + T0) + T1_prev;
    } else {                        // off0 = -1: child p-1 = (w_g + T0[p]) + T1[p-1]
      x[p - 1] = (wg + T0) + T1_prev;
    }
    T1_prev = T1;
  }
  // the child that wraps round the periodic sides (virtual parent W = parent 0)
  if (ODD) x[0] = (wg + T0_first) + T1_prev;
  else x[W - 1] = (wg + T0_first) + T1_prev;
}

// Realisation r from the top row (w = w_g) to row H-1; x holds row H-1 (depth H) on return.
template <typename real, int W, int ROUNDS>
HD void realisation(real x[W], uint32_t seed, uint32_t r, int H, real wg) {
#pragma unroll
  for (int j = 0; j < W; ++j) x[j] = wg;
  int t = 0;
  for (; t + 1 < H - 1; t += 2) {
    row<real, W, 0, ROUNDS>(x, seed, r, (uint32_t)t, wg);
    row<real, W, 1, ROUNDS>(x, seed, r, (uint32_t)(t + 1), wg);
  }
  if (t < H - 1) row<real, W, 0, ROUNDS>(x, seed, r, (uint32_t)t, wg);
}

// observe.hist_bin on u = w64 / mu: -1 below 0, floor(u bpu), at most bins; returns the slot bin + 1
HD int hist_slot(double w64, double mu, double bpu, int bins) {
  double u = w64 / mu;
  if (u < 0.0) return 0;
  double f = floor(u * bpu);
  int b = f >= (double)bins ? bins : (int)f;
  return b + 1;
}

// ---------------------------------------------------------------------------------------- host
template <typename real, int W>
static void host_run(uint32_t seed, int64_t r0, int64_t n, int H, double wg, double mu, double bpu, int bins,
                     int64_t *counts, real *state) {
  for (int64_t i = 0; i < n; ++i) {
    real x[W];
    realisation<real, W, 10>(x, seed, (uint32_t)(r0 + i), H, (real)wg);
    for (int j = 0; j < W; ++j) {
      counts[hist_slot((double)x[j], mu, bpu, bins)] += 1;
      if (state) state[i * W + j] = x[j];
    }
  }
}

#define QC_DISPATCH(FN, ...)                                             \
  if (f64) {                                                             \
    if (W == 32) return FN<double, 32>(__VA_ARGS__, (double *)state), 0; \
    if (W == 64) return FN<double, 64>(__VA_ARGS__, (double *)state), 0; \
    if (W == 16) return FN<double, 16>(__VA_ARGS__, (double *)state), 0; \
  } else {                                                               \
    if (W == 32) return FN<float, 32>(__VA_ARGS__, (float *)state), 0;   \
    if (W == 64) return FN<float, 64>(__VA_ARGS__, (float *)state), 0;   \
    if (W == 16) return FN<float, 16>(__VA_ARGS__, (float *)state), 0;   \
  }                                                                      \
  return -1;

extern "C" {

// the four Philox4x32-10 words of counter c, key (k0, k1)
void qc_host_philox(const uint32_t c[4], uint32_t k0, uint32_t k1, uint32_t out[4]) {
  uint32_t m[4] = {c[0], c[1], c[2], c[3]};
  philox<10>(m, k0, k1);
  memcpy(out, m, sizeof(m));
}

// realisations r0 .. r0+n-1: counts[bins + 2] (+=) of the bottom row, state[n][W] (may be NULL)
int qc_host_run(int f64, int W, uint32_t seed, int64_t r0, int64_t n, int H, double wg, double mu, double bpu,
                int bins, int64_t *counts, void *state) {
  QC_DISPATCH(host_run, seed, r0, n, H, wg, mu, bpu, bins, counts)
}

}  // extern "C"

// ---------------------------------------------------------------------------------------- device
#ifdef __CUDACC__
#define MAX_SLOTS 1024

// The kernel body; two entry points: qreg_kernel (__launch_bounds__(256): ptxas picks the registers, e.g.
// 82 for f32 W = 32, 170 for f64 W = 32, one block per SM) and qreg_kernel_2 (__launch_bounds__(256, 2): at
// least 2 blocks of 256 threads per SM, at most 128 registers per thread); gpu_run's minb (1 or 2) picks one.
template <typename real, int W, int ROUNDS>
__device__ __forceinline__ void qreg_body(uint32_t seed, uint32_t r0, int n, int H, real wg, double mu,
                                          double bpu, int bins, unsigned long long *counts, real *state) {
  __shared__ unsigned int hist[MAX_SLOTS];
  for (int i = threadIdx.x; i < bins + 2; i += blockDim.x) hist[i] = 0u;
  __syncthreads();
  int b = blockIdx.x * blockDim.x + threadIdx.x;
  if (b < n) {
    real x[W];
    realisation<real, W, ROUNDS>(x, seed, r0 + (uint32_t)b, H, wg);
#pragma unroll
    for (int j = 0; j < W; ++j) atomicAdd(&hist[hist_slot((double)x[j], mu, bpu, bins)], 1u);
    if (state) {
#pragma unroll
      for (int j = 0; j < W; ++j) state[(size_t)j * n + b] = x[j];   // [column][realisation]: coalesced
    }
  }
  __syncthreads();
  for (int i = threadIdx.x; i < bins + 2; i += blockDim.x)
    if (hist[i]) atomicAdd(&counts[i], (unsigned long long)hist[i]);
}

template <typename real, int W, int ROUNDS>
__global__ void __launch_bounds__(256) qreg_kernel(uint32_t seed, uint32_t r0, int n, int H, real wg, double mu,
                                                   double bpu, int bins, unsigned long long *counts, real *state) {
  qreg_body<real, W, ROUNDS>(seed, r0, n, H, wg, mu, bpu, bins, counts, state);
}

template <typename real, int W, int ROUNDS>
__global__ void __launch_bounds__(256, 2) qreg_kernel_2(uint32_t seed, uint32_t r0, int n, int H, real wg, double mu,
                                                        double bpu, int bins, unsigned long long *counts, real *state) {
  qreg_body<real, W, ROUNDS>(seed, r0, n, H, wg, mu, bpu, bins, counts, state);
}

static char qc_err[512];

#define CK(x)                                                                               \
  do {                                                                                      \
    cudaError_t e_ = (x);                                                                   \
    if (e_ != cudaSuccess) {                                                                \
      snprintf(qc_err, sizeof(qc_err), "%s: %s (line %d)", #x, cudaGetErrorString(e_), __LINE__); \
      return -2;                                                                            \
    }                                                                                       \
  } while (0)

// repeat timed launches (after one warm-up); times[i] = seconds of launch i (memset of the histogram,
// the kernel, the copy of the counts to the host), counts and state of the last launch
template <typename real, int W>
static int gpu_run(uint32_t seed, int64_t n, int H, double wg, double mu, double bpu, int bins, int repeat,
                   int rounds, int minb, int64_t *counts, double *times, real *state) {
  if (minb != 1 && !(minb == 2 && rounds == 10)) {
    snprintf(qc_err, sizeof(qc_err), "minb %d with %d rounds not compiled (1, or 2 with 10 rounds)", minb, rounds);
    return -3;
  }
  if (bins + 2 > MAX_SLOTS) { snprintf(qc_err, sizeof(qc_err), "too many bins"); return -3; }
  unsigned long long *dc = 0;
  real *ds = 0;
  CK(cudaMalloc(&dc, sizeof(unsigned long long) * (bins + 2)));
  if (state) CK(cudaMalloc(&ds, sizeof(real) * (size_t)n * W));
  cudaEvent_t e0, e1;
  CK(cudaEventCreate(&e0));
  CK(cudaEventCreate(&e1));
  int threads = 256, blocks = (int)((n + threads - 1) / threads);
  for (int it = -1; it < repeat; ++it) {
    CK(cudaEventRecord(e0));
    CK(cudaMemsetAsync(dc, 0, sizeof(unsigned long long) * (bins + 2)));
    if (rounds == 7)
      qreg_kernel<real, W, 7><<<blocks, threads>>>(seed, 0u, (int)n, H, (real)wg, mu, bpu, bins, dc, ds);
    else if (minb == 2)
      qreg_kernel_2<real, W, 10><<<blocks, threads>>>(seed, 0u, (int)n, H, (real)wg, mu, bpu, bins, dc, ds);
    else
      qreg_kernel<real, W, 10><<<blocks, threads>>>(seed, 0u, (int)n, H, (real)wg, mu, bpu, bins, dc, ds);
    CK(cudaGetLastError());
    CK(cudaMemcpy(counts, dc, sizeof(int64_t) * (bins + 2), cudaMemcpyDeviceToHost));
    CK(cudaEventRecord(e1));
    CK(cudaEventSynchronize(e1));
    float ms = 0.f;
    CK(cudaEventElapsedTime(&ms, e0, e1));
    if (it >= 0) times[it] = 1e-3 * ms;
  }
  if (state) {
    // back to [realisation][column] on the host
    real *tmp = new real[(size_t)n * W];
    cudaError_t e = cudaMemcpy(tmp, ds, sizeof(real) * (size_t)n * W, cudaMemcpyDeviceToHost);
    for (int64_t b = 0; b < n; ++b)
      for (int j = 0; j < W; ++j) state[b * W + j] = tmp[(size_t)j * n + b];
    delete[] tmp;
    CK(e);
    CK(cudaFree(ds));
  }
  CK(cudaFree(dc));
  cudaEventDestroy(e0);
  cudaEventDestroy(e1);
  return 0;
}

template <typename real, int W>
static int gpu_regs(int rounds, int minb) {
  cudaFuncAttributes a;
  cudaError_t e = rounds == 7 ? cudaFuncGetAttributes(&a, qreg_kernel<real, W, 7>)
                  : minb == 2 ? cudaFuncGetAttributes(&a, qreg_kernel_2<real, W, 10>)
                              : cudaFuncGetAttributes(&a, qreg_kernel<real, W, 10>);
  if (e != cudaSuccess) return -1;
  return a.numRegs * 1000 + (int)(a.localSizeBytes > 999 ? 999 : a.localSizeBytes);
}

extern "C" {
const char *qc_gpu_error(void) { return qc_err; }

int qc_gpu_run(int f64, int W, uint32_t seed, int64_t n, int H, double wg, double mu, double bpu, int bins,
               int repeat, int rounds, int minb, int64_t *counts, double *times, void *state) {
  if (f64) {
    if (W == 32) return gpu_run<double, 32>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (double *)state);
    if (W == 64) return gpu_run<double, 64>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (double *)state);
    if (W == 16) return gpu_run<double, 16>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (double *)state);
  } else {
    if (W == 32) return gpu_run<float, 32>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (float *)state);
    if (W == 64) return gpu_run<float, 64>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (float *)state);
    if (W == 16) return gpu_run<float, 16>(seed, n, H, wg, mu, bpu, bins, repeat, rounds, minb, counts, times, (float *)state);
  }
  snprintf(qc_err, sizeof(qc_err), "width %d not compiled (16, 32, 64)", W);
  return -1;
}

// registers per thread * 1000 + local (spill) bytes of the kernel (at most 999), or -1
int qc_gpu_regs(int f64, int W, int rounds, int minb) {
  if (f64) {
    if (W == 32) return gpu_regs<double, 32>(rounds, minb);
    if (W == 64) return gpu_regs<double, 64>(rounds, minb);
    if (W == 16) return gpu_regs<double, 16>(rounds, minb);
  } else {
    if (W == 32) return gpu_regs<float, 32>(rounds, minb);
    if (W == 64) return gpu_regs<float, 64>(rounds, minb);
    if (W == 16) return gpu_regs<float, 16>(rounds, minb);
  }
  return -1;
}
}  // extern "C"
#endif
