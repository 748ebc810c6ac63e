"""The kernels' vector width: 512 bits asked for on AVX-512 CPUs, a user's own CPU features kept."""

from unittest import mock

from numba.core import config

import terrainnav._kernels as kernels


def _run(user_features, host_features):
    with mock.patch.object(config, "CPU_FEATURES", user_features), \
            mock.patch("numba.core.codegen.get_host_cpu_features", return_value=host_features):
        kernels._prefer_wide_vectors()
        return config.CPU_FEATURES


def test_avx512_host_gets_wide_vectors():
    assert _run(None, "+avx2,+avx512f,+fma") == "+avx2,+avx512f,+fma,-prefer-256-bit"


def test_other_hosts_and_users_features_are_left_alone():
    assert _run(None, "+avx2,+fma,-avx512f") is None
    assert _run(None, "") is None  # LLVM could not tell
    assert _run("+avx2", "+avx2,+avx512f") == "+avx2"
