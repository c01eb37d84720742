"""Python language models the tests configure (tests/plugins/lm/python)."""
import mic


class Answers:
    """'sofa' to the GOSP object prompt, 'living room' to the room prompt."""

    def __init__(self, params, context):
        self.calls = 0

    def model_id(self):
        return "fixture-answers@1"

    def complete(self, batch):
        out = []
        for request in batch:
            c = mic.LmCompletion()
            c.text = " living room." if "usually appear" in request.prompt else " sofa."
            c.finish_reason = "stop"
            # Token counts as a model reports them: the prompt's words, 2 for the answer.
            c.prompt_tokens = len(request.prompt.split())
            c.completion_tokens = 2
            out.append(c)
        return out


class TooFew(Answers):
    def complete(self, batch):
        return []
