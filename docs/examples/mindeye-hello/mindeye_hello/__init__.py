"""An example third-party plugin: a voice that prints its sentence with a prefix."""

from pydantic import BaseModel, ConfigDict

from mindeye_kit import Speech, hookimpl


class PrintVoice:
    """Prints each sentence instead of speaking it."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")
        prefix: str = "[voice]"

    def __init__(self, **options):
        self.options = self.Options(**options)  # the defaults live in Options only

    def say(self, text, *, out_dir=None):
        print(f"{self.options.prefix} {text}")
        return Speech(text=text, played=True)


@hookimpl
def register_voices(register):
    register("hello-print", PrintVoice, description="Prints sentences (example plugin)")
