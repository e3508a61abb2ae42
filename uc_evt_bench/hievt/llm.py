"""Language-model backends: the paper's chain-of-thought prompt, its answer format, two ways to ask.

- ``openai``: any OpenAI-compatible chat-completions server (OpenAI, vLLM,
  Ollama, llama.cpp's server). Settings by argument or environment:
  ``HIEVT_OPENAI_BASE_URL`` (else ``OPENAI_BASE_URL``, else
  https://api.openai.com/v1), ``HIEVT_OPENAI_MODEL`` (default gpt-4o),
  ``HIEVT_OPENAI_API_KEY`` (else ``OPENAI_API_KEY``; none for local servers),
  ``HIEVT_OPENAI_TIMEOUT_S`` (default 10).
- ``llama-cpp``: a local GGUF file through llama-cpp-python (optional extra),
  ``HIEVT_LLAMA_MODEL_PATH``.
"""

from __future__ import annotations

import json
import os
import re
import socket
import urllib.error
import urllib.request
from pathlib import Path

from uc_evt_bench.geometry import Box
from uc_evt_bench.hievt.goal import apply_delta
from uc_evt_bench.hievt.semantics import parse_target

SYSTEM_PROMPT = (Path(__file__).with_name("system_prompt.txt")).read_text()


class BackendError(RuntimeError):
    """A backend gave no usable answer; the message says why."""


class BackendUnreachable(BackendError):
    """No server answers at the backend's address at all (not a timeout, not an error answer)."""


def user_message(instruction: str, current_bbox: Box) -> str:
    """The [input:] block of the paper's prompt example."""
    box = ", ".join(f"{v:.2f}" for v in current_bbox)
    return f'Instruction: "{instruction}"\nCurrent bounding box: [{box}].'


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_CATEGORY = re.compile(r"\*\*Target category:?\*\*:?\s*\[?([^\]\n]*)\]?", re.IGNORECASE)
_INCREMENT = re.compile(r"\*\*Bounding Box Increment:?\*\*", re.IGNORECASE)
_VECTOR = re.compile(rf"\[\s*({_NUM})\s*,\s*({_NUM})\s*,\s*({_NUM})\s*,\s*({_NUM})\s*\]")


def parse_reply(reply: str) -> tuple[str | None, tuple[str, ...], Box]:
    """(category, attributes, increment) from an answer in the paper's format.

    The increment is the last [dcx, dcy, dw, dh] after **Bounding Box Increment:**,
    since the chain of thought comes first and the vector ends it.
    """
    if not isinstance(reply, str) or not reply.strip():
        raise BackendError("the model's reply is empty")
    mark = _INCREMENT.search(reply)
    if mark is None:
        raise BackendError(f"reply lacks '**Bounding Box Increment:**': {reply[:120]!r}")
    vectors = _VECTOR.findall(reply[mark.end():])
    if not vectors:
        raise BackendError(f"reply has no [dcx, dcy, dw, dh] after '**Bounding Box Increment:**': {reply[:120]!r}")
    delta = tuple(float(v) for v in vectors[-1])
    category = attributes = None
    m = _CATEGORY.search(reply)
    if m:
        target = parse_target(m.group(1))
        category = target.category or (m.group(1).strip().lower() or None)
        attributes = target.attributes
    return category, attributes or (), delta  # type: ignore[return-value]


def goal_from_reply(reply: str, current_bbox: Box) -> tuple[str | None, tuple[str, ...], Box, Box]:
    """(category, attributes, G*, dG) with G* = G + dG (paper, eq. 1)."""
    category, attributes, delta = parse_reply(reply)
    try:
        goal = apply_delta(current_bbox, delta)
    except ValueError as exc:
        raise BackendError(str(exc)) from None
    return category, attributes, goal, delta


def post_json(url: str, body: bytes, timeout_s: float, headers: dict | None = None, server: str | None = None) -> bytes:
    """POST the JSON ``body`` to ``url``; the answer's bytes. An error answer or no answer within ``timeout_s``
    raises ``BackendError``, a server that cannot be reached ``BackendUnreachable`` (messages name ``server``)."""
    server = server or url
    request = urllib.request.Request(url, data=body, headers={"Content-Type": "application/json", **(headers or {})},
                                     method="POST")
    try:
        with urllib.request.urlopen(request, timeout=timeout_s) as response:
            return response.read()
    except urllib.error.HTTPError as exc:
        detail = exc.read()[:200].decode(errors="replace")
        raise BackendError(f"{server} answered HTTP {exc.code}: {detail}") from None
    except (TimeoutError, socket.timeout):
        raise BackendError(f"{server} gave no answer within {timeout_s:g} s") from None
    except urllib.error.URLError as exc:
        if isinstance(exc.reason, (TimeoutError, socket.timeout)):
            raise BackendError(f"{server} gave no answer within {timeout_s:g} s") from None
        raise BackendUnreachable(f"cannot reach {server}: {exc.reason}") from None


class OpenAIChatBackend:
    """Asks an OpenAI-compatible /chat/completions endpoint, with the paper's system prompt."""

    name = "openai"

    def __init__(self, base_url: str | None = None, model: str | None = None, api_key: str | None = None,
                 timeout_s: float | None = None, temperature: float = 0.0, max_tokens: int = 400):
        env = os.environ.get
        self.base_url = (base_url or env("HIEVT_OPENAI_BASE_URL") or env("OPENAI_BASE_URL")
                         or "https://api.openai.com/v1").rstrip("/")
        self.model = model or env("HIEVT_OPENAI_MODEL") or "gpt-4o"
        self.api_key = api_key if api_key is not None else (env("HIEVT_OPENAI_API_KEY") or env("OPENAI_API_KEY"))
        self.timeout_s = float(timeout_s if timeout_s is not None else env("HIEVT_OPENAI_TIMEOUT_S", "10"))
        if not self.timeout_s > 0:
            raise ValueError(f"timeout_s must be > 0, got {self.timeout_s!r}")
        self.temperature, self.max_tokens = temperature, max_tokens

    def complete(self, instruction: str, current_bbox: Box) -> str:
        """The assistant's reply text."""
        return self.chat([{"role": "system", "content": SYSTEM_PROMPT},
                          {"role": "user", "content": user_message(instruction, current_bbox)}])

    def chat(self, messages: list[dict]) -> str:
        """The assistant's reply text to ``messages`` (also the ``vlm`` baseline's, with its own prompt)."""
        body = json.dumps({
            "model": self.model,
            "messages": messages,
            "temperature": self.temperature,
            "max_tokens": self.max_tokens,
        }).encode()
        headers = {"Authorization": f"Bearer {self.api_key}"} if self.api_key else {}
        payload = post_json(f"{self.base_url}/chat/completions", body, self.timeout_s, headers, server=self.base_url)
        try:
            return json.loads(payload)["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError):
            raise BackendError(f"not a chat-completions answer: {payload[:120]!r}") from None


class LlamaCppBackend:
    """Runs a local GGUF model through llama-cpp-python (pip install llama-cpp-python)."""

    name = "llama-cpp"

    def __init__(self, model_path: str | None = None, n_ctx: int = 2048, n_threads: int | None = None,
                 temperature: float = 0.0, max_tokens: int = 400):
        path = model_path or os.environ.get("HIEVT_LLAMA_MODEL_PATH")
        if not path:
            raise ValueError("the llama-cpp backend needs model_path= or HIEVT_LLAMA_MODEL_PATH (a .gguf file)")
        if not Path(path).is_file():
            raise FileNotFoundError(f"GGUF model not found: {path}")
        try:
            from llama_cpp import Llama
        except ImportError as exc:
            raise RuntimeError("the llama-cpp backend needs the optional extra: pip install llama-cpp-python") from exc
        self._llm = Llama(model_path=str(path), n_ctx=n_ctx, n_threads=n_threads, verbose=False)
        self.temperature, self.max_tokens = temperature, max_tokens

    def complete(self, instruction: str, current_bbox: Box) -> str:
        """The model's reply text."""
        out = self._llm.create_chat_completion(
            messages=[{"role": "system", "content": SYSTEM_PROMPT},
                      {"role": "user", "content": user_message(instruction, current_bbox)}],
            temperature=self.temperature, max_tokens=self.max_tokens,
        )
        try:
            return out["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise BackendError(f"llama.cpp returned no message: {str(out)[:120]}") from None
