"""Compiled entry points of blocks: :mod:`prescribed.blocks.compile`, under its former name."""

from .blocks.compile import (
    BlockCompileError,
    BlockError,
    CompiledBlock,
    compiled_block,
    where,
)
from .blocks.entry import jit_options

__all__ = [
    "BlockCompileError",
    "BlockError",
    "CompiledBlock",
    "compiled_block",
    "jit_options",
    "where",
]
