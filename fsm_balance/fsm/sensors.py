"""Load-time checks of what a state needs from the robot module's sensors (so ``fsm-balance check``
reports them with their file:line, before any physics)."""

from __future__ import annotations

from fsm_balance.errors import ConfigError
from fsm_balance.fsm.executor import StateDef, StateLibrary


def require_force_sensor(definition: StateDef, library: StateLibrary, surface: str, key_name: str) -> None:
    """``surface`` must carry an F/T sensor in the robot module; the error points at ``key_name``."""
    module = library.ctx.services.get("module")
    if module is None:
        return
    sensed = {fs.surface for fs in module.config.force_sensors.values()}
    if surface not in sensed:
        raise ConfigError(f"surface '{surface}' has no force sensor (sensed: {', '.join(sorted(sensed)) or 'none'}); "
                          f"give one in the robot module or set {key_name}: null",
                          mark=definition.raw.mark_of(key_name), path=f"states.{definition.name}.{key_name}")


class ForceGuardedContact:
    """Mixin of the contact states whose config has ``surface`` and an optional ``force`` [N] stop
    (AddContact, RemoveContact): a ``force`` needs an F/T sensor on ``surface``, checked at load so
    ``fsm-balance check`` reports it with the file:line of the state's ``force``."""

    @classmethod
    def validate_definition(cls, definition: StateDef, library: StateLibrary) -> None:
        if definition.config.force is not None:
            require_force_sensor(definition, library, definition.config.surface, "force")
