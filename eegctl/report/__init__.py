"""eegctl.report"""
