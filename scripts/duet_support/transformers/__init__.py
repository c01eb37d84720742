"""A minimal stand-in, written for mic, for the two `transformers` names that
DUET's map_nav_src/models/vilmodel.py and vlnbert_init.py import, so that
DUET's model can be built under Debian's python3-torch without Hugging Face's
package. Only what constructing GlocalTextPathNavCMT needs: a config object
with attributes, and BertPreTrainedModel's `config` / `init_weights` /
`_init_weights` semantics (normal(0, initializer_range) for Linear and
Embedding weights, zero biases, a zero padding row, LayerNorm 1 / 0).
"""
import json

from torch import nn


class PretrainedConfig:
    def __init__(self, **kwargs):
        self.output_attentions = False
        self.output_hidden_states = False
        self.initializer_range = 0.02
        for key, value in kwargs.items():
            setattr(self, key, value)

    @classmethod
    def from_json_file(cls, path):
        with open(path) as f:
            return cls(**json.load(f))

    def to_dict(self):
        return dict(self.__dict__)


class BertPreTrainedModel(nn.Module):
    base_model_prefix = "bert"

    def __init__(self, config, *args, **kwargs):
        super().__init__()
        self.config = config

    def init_weights(self):
        self.apply(self._init_weights)

    def _init_weights(self, module):
        std = self.config.initializer_range
        if isinstance(module, nn.Linear):
            module.weight.data.normal_(mean=0.0, std=std)
            if module.bias is not None:
                module.bias.data.zero_()
        elif isinstance(module, nn.Embedding):
            module.weight.data.normal_(mean=0.0, std=std)
            if module.padding_idx is not None:
                module.weight.data[module.padding_idx].zero_()
        elif isinstance(module, nn.LayerNorm):
            module.bias.data.zero_()
            module.weight.data.fill_(1.0)
