"""A tiny, randomly initialised SegFormer with the 150 ADE20K labels, saved as a local model folder.

Built from a SegformerConfig and saved with save_pretrained, so the code under
test loads it with from_pretrained exactly as it would load SegFormer-B0/B2.
"""

import json
from pathlib import Path

ADE20K_LABELS = Path(__file__).resolve().parents[1] / "data" / "ade20k_id2label.json"


def tiny_segformer(folder, force_class=None, input_size=64, seed=0):
    """Write the model to ``folder``; with ``force_class`` its classifier bias makes it predict that class."""
    import torch
    from transformers import SegformerConfig, SegformerForSemanticSegmentation

    id2label = {int(k): v for k, v in json.loads(ADE20K_LABELS.read_text()).items()}
    config = SegformerConfig(
        num_labels=150, id2label=id2label, label2id={v: k for k, v in id2label.items()},
        hidden_sizes=[8, 16, 24, 32], depths=[1, 1, 1, 1], num_attention_heads=[1, 1, 1, 1],
        decoder_hidden_size=16, sr_ratios=[8, 4, 2, 1],
    )
    torch.manual_seed(seed)
    model = SegformerForSemanticSegmentation(config).eval()
    with torch.no_grad():  # batch-norm statistics as training leaves them (a new model's are the identity)
        norm = model.decode_head.batch_norm
        fused = []
        hook = model.decode_head.linear_fuse.register_forward_hook(lambda m, i, out: fused.append(out))
        model(pixel_values=torch.randn(4, 3, input_size, input_size))
        hook.remove()
        norm.running_mean.copy_(fused[0].mean(dim=(0, 2, 3)))
        norm.running_var.copy_(fused[0].var(dim=(0, 2, 3)))
        norm.weight.normal_(1.0, 0.2)
        norm.bias.normal_(0.0, 0.2)
    if force_class is not None:
        with torch.no_grad():
            model.decode_head.classifier.bias.fill_(-50.0)
            model.decode_head.classifier.bias[force_class] = 50.0
    folder = Path(folder)
    model.save_pretrained(folder)
    (folder / "preprocessor_config.json").write_text(json.dumps({
        "image_processor_type": "SegformerImageProcessor", "do_resize": True,
        "size": {"height": input_size, "width": input_size}, "do_normalize": True,
        "image_mean": [0.485, 0.456, 0.406], "image_std": [0.229, 0.224, 0.225]}))
    return folder
