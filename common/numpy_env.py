"""The environment numpy must start with for batched runs to equal the single-run path bit for bit.

Data only (no numpy import): a process applies it before numpy is first imported (the campaign's workers,
Dask workers, the test suite), since numpy reads it once, at import.

numpy's AVX-512 loops (SVML) give arcsin, arctan2, exp, log and power within an ulp of libm but not equal to
it, and closed loops amplify an ulp to 1e-6 in 15 s; with them off (names of numpy 1.x and 2.x; numpy ignores
the ones it does not dispatch) the batched runs are bit-equal to the single-run path (pure-Python math). It
costs about a third of the batched speed where the CPU has AVX-512. Also no transparent-huge-page advice on
numpy's large arrays: where the kernel cannot give huge pages, the advice makes the first touch of a batch's
kept columns 3 times slower (about 55 ns a vehicle-step of recording, docs/campaigns.md "Speed").
"""

from __future__ import annotations

NUMPY_ENV = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR AVX512F AVX512CD AVX512_SKX "
    "AVX512_CLX AVX512_CNL AVX512_KNL AVX512_KNM",
    "NUMPY_MADVISE_HUGEPAGE": "0",
}
