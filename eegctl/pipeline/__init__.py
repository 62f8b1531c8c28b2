"""eegctl.pipeline"""
