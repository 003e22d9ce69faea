"""Monte Carlo campaigns (see ``adcskit.campaign.runner``)."""

from adcskit.campaign.runner import CampaignError, run_campaign, simulate_chunk

__all__ = ["CampaignError", "run_campaign", "simulate_chunk"]
