"""Campaigns of trials (local workers or Ray; records in ``trials.jsonl``; ``--resume``) and the one report writer."""
