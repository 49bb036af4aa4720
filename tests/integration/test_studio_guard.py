"""Which Host headers name the studio, bound to loopback or beyond it."""

import pytest

from tests.requirements import require_extra_here

require_extra_here("studio", "starlette", "uvicorn")

from prescribed.studio.guard import (  # noqa: E402
    cookie_name,
    host_allowed,
    new_token,
    split_host,
)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("127.0.0.1:8050", ("127.0.0.1", 8050)),
        ("[::1]:8050", ("[::1]", 8050)),
        ("LocalHost:80", ("localhost", 80)),
        ("localhost", ("localhost", None)),
        ("[::1]x", ("", None)),
        ("a:b:c", ("a:b:c", None)),
    ],
)
def test_split_host(value, expected):
    assert split_host(value) == expected


def test_only_this_machine_at_this_port_on_loopback():
    for ok in ("127.0.0.1:8050", "127.3.2.1:8050", "localhost:8050", "[::1]:8050"):
        assert host_allowed(ok, 8050)
    for bad in (
        "127.0.0.1:8051",
        "127.0.0.1",
        "evil.example:8050",
        "192.168.1.5:8050",
        "localhost.evil.example:8050",
        "0.0.0.0:8050",
        "",
    ):
        assert not host_allowed(bad, 8050)


def test_beyond_loopback_the_bound_address_and_still_no_names():
    assert host_allowed("192.168.1.5:8050", 8050, bound="192.168.1.5")
    assert not host_allowed("192.168.1.6:8050", 8050, bound="192.168.1.5")
    assert host_allowed("192.168.1.6:8050", 8050, bound="0.0.0.0")
    assert not host_allowed("evil.example:8050", 8050, bound="0.0.0.0")
    assert host_allowed("localhost:8050", 8050, bound="0.0.0.0")


def test_tokens_are_fresh_and_cookies_per_port():
    assert new_token() != new_token() and len(new_token()) >= 40
    assert cookie_name(8050) != cookie_name(8051)
