"""eegctl.model"""
