"""The base of every validated config model: unknown keys are rejected (with their path), values are frozen,
and NaN or infinity is refused in every float (a NaN passes no range check and poisons every metric)."""

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
