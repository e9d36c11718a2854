"""max_memory= (issue 27): a map build past the memory limit is refused before it starts."""

import time

import pytest

import dexspace as ds


def test_a_fine_voxel_is_refused_at_once_naming_max_memory(failed):
    started = time.monotonic()
    with pytest.raises(ValueError) as e:
        ds.DexterityMap.build(failed, voxel=0.0625, max_memory="4G")
    assert time.monotonic() - started < 10
    text = str(e.value)
    assert "\n" not in text
    assert 'max_memory="6G"' in text and "needs about 5.4 GiB" in text and "4.0 GiB (given)" in text


def test_max_memory_lowers_and_lifts_the_limit(failed):
    with pytest.raises(ValueError, match="max_memory"):
        ds.DexterityMap.build(failed, voxel=2.0, samples=20_000, max_memory="1M")
    m = ds.DexterityMap.build(failed, voxel=2.0, samples=20_000, max_memory=64 << 30)
    assert len(m.query([[0.0, 6.0, -3.0]])) == 1


@pytest.mark.parametrize("bad", ["2GB", "0", "-1G", "1e9", 0, -5])
def test_bad_max_memory_values_name_the_keyword(failed, bad):
    with pytest.raises(ValueError, match="max_memory"):
        ds.DexterityMap.build(failed, voxel=2.0, samples=1000, max_memory=bad)


def test_a_wrong_type_is_a_type_error(failed):
    with pytest.raises(TypeError, match="max_memory"):
        ds.DexterityMap.build(failed, voxel=2.0, samples=1000, max_memory=[1])
