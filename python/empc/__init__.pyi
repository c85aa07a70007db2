from typing import Any, Optional

from ._empc import (
    Mpqp as Mpqp,
    OnlineSolver as OnlineSolver,
    Partition as Partition,
    Region as Region,
    Report as Report,
    Solution as Solution,
    Trace as Trace,
    __version__ as __version__,
    example as example,
    verify as verify,
)

def from_ppopt(program: Any, name: Optional[str] = None) -> Mpqp: ...
def to_ppopt(mpqp: Mpqp, post_process: bool = True) -> Any: ...
