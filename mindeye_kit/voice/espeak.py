"""espeak-ng, where it is installed: small and robotic, but present on many Linux machines."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import wave
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..errors import PluginError
from ..types import Speech
from .playback import play_or_save


def espeak_binary() -> str | None:
    return shutil.which("espeak-ng") or shutil.which("espeak")


class EspeakVoice:
    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")
        voice: str = Field("en-us", description="espeak-ng voice name (espeak-ng --voices)")
        speed: int = Field(160, ge=80, le=450, description="words per minute")
        play: bool = Field(True, description="play through the speaker when one exists")

    def __init__(self, **options):
        self.options = self.Options(**options)
        self.binary = espeak_binary()
        if self.binary is None:
            raise PluginError("voice 'espeak': espeak-ng is not installed; install it "
                              "(`apt-get install espeak-ng`) or use voice 'piper'")

    @classmethod
    def doctor(cls, **options) -> list[str]:
        if espeak_binary() is None:
            return ["espeak-ng is not installed: apt-get install espeak-ng (or use voice 'piper')"]
        return []

    def synthesize(self, text: str) -> tuple[np.ndarray, int]:
        o = self.options
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "out.wav"
            done = subprocess.run([self.binary, "-v", o.voice, "-s", str(o.speed),
                                   "-w", str(path), text], capture_output=True, timeout=30)
            if done.returncode != 0:
                raise PluginError(f"voice 'espeak': espeak-ng failed: "
                                  f"{done.stderr.decode(errors='replace').strip()}")
            with wave.open(str(path), "rb") as wav:
                rate = wav.getframerate()
                audio = np.frombuffer(wav.readframes(wav.getnframes()), dtype=np.int16)
        return audio, rate

    def say(self, text: str, *, out_dir: Path | None = None) -> Speech:
        audio, rate = self.synthesize(text)
        played, wav, problem = play_or_save(audio, rate, text, out_dir=out_dir,
                                            play=self.options.play)
        self.last_problem = problem
        return Speech(text=text, played=played, wav_path=wav, duration_s=len(audio) / rate)
